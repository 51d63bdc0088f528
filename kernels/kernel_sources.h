/* SPDX-License-Identifier: MIT */
#ifndef GB_KERNEL_SOURCES_H
#define GB_KERNEL_SOURCES_H

/* Kernel sources embedded at build time by kernels/embed.c, each .cl with the headers and parts
 * it includes inlined under #line markers. Names are paths relative to kernels/ ("gbgi/gbgi.cl").
 * The table ends with a {NULL, NULL} entry. */
typedef struct gb_kernel_source {
    const char *name;
    const char *source;
} gb_kernel_source;

extern const gb_kernel_source gb_kernel_sources[];
extern const unsigned gb_kernel_source_count;

#endif
