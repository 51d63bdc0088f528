# SPDX-License-Identifier: MIT
# scene/environment.h: the lat-long convention (Cycles' through Blender's glTF axes), rotation,
# chi² of the importance sampling, pdf normalisation, .hdr/.exr maps and bad ones. Pure CPU.
gb_add_test(environment SOURCES test_environment.c LABELS cpu TIMEOUT 300)
if(GB_SANITIZE)
  target_compile_definitions(test_environment PRIVATE GB_TEST_SANITIZE=1)
endif()
target_include_directories(test_environment PRIVATE ${PROJECT_SOURCE_DIR}/kernels)
