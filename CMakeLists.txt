# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(gbgi VERSION 0.1.0 LANGUAGES C CXX)

option(GB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GB_WERROR "Treat compiler warnings as errors" OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(PkgConfig REQUIRED)
find_package(OpenCL REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenEXR 3 REQUIRED CONFIG)
find_package(TinyGLTF REQUIRED CONFIG)
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
# MPI (issue 24: one render's rounds across ranks): on by default when CMake finds it;
# -DGB_MPI=OFF builds the one-process group (host/dist/dist_single.c) and links no MPI library.
if(NOT DEFINED GB_MPI OR GB_MPI)
  find_package(MPI COMPONENTS C)
endif()
option(GB_MPI "Distribute a render's rounds over MPI ranks (mpirun, srun)" ${MPI_C_FOUND})
if(GB_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "GB_MPI=ON but CMake found no MPI for C (Debian: apt-get install openmpi-bin libopenmpi-dev)")
endif()

add_compile_options(-Wall -Wextra)
if(GB_WERROR)
  add_compile_options(-Werror)
endif()
add_compile_definitions(_POSIX_C_SOURCE=200809L _DEFAULT_SOURCE CL_TARGET_OPENCL_VERSION=120)
if(GB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

enable_testing()
add_subdirectory(kernels)
add_subdirectory(host)
add_subdirectory(tests)

# cmake --install: the program, its manual page and its bash completion where Debian expects
# them (bin/, share/man/man1/, share/bash-completion/completions/; tests/docs.cmake checks).
include(GNUInstallDirs)
install(TARGETS gbgi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES docs/gbgi.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES tools/bash-completion/gbgi DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
