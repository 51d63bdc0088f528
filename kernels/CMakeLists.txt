# SPDX-License-Identifier: MIT
# Embeds every kernels/*/*.cl (with the headers and .cl parts it includes inlined) into
# gb_kernel_sources. Every header of kernels/*/ is a dependency: a kernel edit rebuilds.
add_executable(gb_embed embed.c)
# The tool runs at build time only: keep sanitizers out of it.
target_compile_options(gb_embed PRIVATE -fno-sanitize=all)
target_link_options(gb_embed PRIVATE -fno-sanitize=all)

file(GLOB GB_KERNEL_FILES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cl)
file(GLOB GB_KERNEL_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.h)
list(SORT GB_KERNEL_FILES)
set(GB_KERNEL_SOURCES_C ${CMAKE_CURRENT_BINARY_DIR}/gb_kernel_sources.c)
add_custom_command(
  OUTPUT ${GB_KERNEL_SOURCES_C}
  COMMAND gb_embed ${GB_KERNEL_SOURCES_C} ${CMAKE_CURRENT_SOURCE_DIR} ${GB_KERNEL_FILES}
  DEPENDS gb_embed ${GB_KERNEL_HEADERS} ${GB_KERNEL_FILES}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "Embedding OpenCL kernel sources")
add_library(gb_kernel_sources STATIC ${GB_KERNEL_SOURCES_C})
target_include_directories(gb_kernel_sources PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
