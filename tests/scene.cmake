# SPDX-License-Identifier: MIT
# glTF loader, validation and the built-in Cornell box (host only). The scenes it loads are in
# scenes/test/ and scenes/bad/ (written by tools/make_test_scenes.py).
gb_add_test(scene SOURCES test_scene.c LABELS cpu TIMEOUT 120)
# Khronos glTF-Sample-Models (scenes/khronos/): each loads or is refused with its reason.
gb_add_test(khronos SOURCES test_khronos.c LABELS cpu TIMEOUT 120)

# libFuzzer harness over the loader (tests/fuzz/README.md). It compiles the loader's own sources
# with coverage instrumentation instead of linking gb_core, so only clang is needed.
option(GB_FUZZ "Build the libFuzzer harness tests/fuzz/fuzz_scene (clang only)" OFF)
if(GB_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GB_FUZZ=ON needs clang: configure with CC=clang CXX=clang++")
  endif()
  file(GLOB GB_FUZZ_SCENE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/scene/*.c
       ${PROJECT_SOURCE_DIR}/host/scene/*.cpp)
  add_executable(fuzz_scene fuzz/fuzz_scene.c ${GB_FUZZ_SCENE_SOURCES}
                 ${PROJECT_SOURCE_DIR}/host/core/alloc.c ${PROJECT_SOURCE_DIR}/host/core/log.c
                 ${PROJECT_SOURCE_DIR}/host/core/file.c ${PROJECT_SOURCE_DIR}/host/core/status.c)
  target_include_directories(fuzz_scene PRIVATE ${PROJECT_SOURCE_DIR}/host
                             ${PROJECT_SOURCE_DIR}/kernels)
  target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_scene PRIVATE TinyGLTF::TinyGLTF PkgConfig::STB Threads::Threads m)
endif()
