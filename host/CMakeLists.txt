# SPDX-License-Identifier: MIT
# gb_core: every host source but main(). Sources are globbed per module folder so that new
# files join the library without editing this list.
file(GLOB GB_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/core/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.c ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/trace/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/cl/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/graph/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/image/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/dist/*.c
     ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.c)
list(FILTER GB_CORE_SOURCES EXCLUDE REGEX ".*/cli/main\\.c$")
# The process group: MPI ranks, or one process without any MPI library (host/dist/dist.h).
if(GB_MPI)
  list(FILTER GB_CORE_SOURCES EXCLUDE REGEX ".*/dist/dist_single\\.c$")
else()
  list(FILTER GB_CORE_SOURCES EXCLUDE REGEX ".*/dist/dist_mpi\\.c$")
endif()
add_library(gb_core STATIC ${GB_CORE_SOURCES})
target_include_directories(gb_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/kernels
                           ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(gb_core PUBLIC GB_VERSION="${PROJECT_VERSION}"
                           GB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(gb_core PUBLIC gb_kernel_sources OpenCL::OpenCL embree OpenEXR::OpenEXRCore
                      TinyGLTF::TinyGLTF PkgConfig::STB OpenMP::OpenMP_C Threads::Threads m)
if(GB_MPI)
  target_link_libraries(gb_core PUBLIC MPI::MPI_C)
endif()

add_executable(gbgi cli/main.c)
target_link_libraries(gbgi PRIVATE gb_core)
set_target_properties(gbgi PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
