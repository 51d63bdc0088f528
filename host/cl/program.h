/* SPDX-License-Identifier: MIT */
#ifndef GB_CL_PROGRAM_H
#define GB_CL_PROGRAM_H

#include "cl/device.h"

/* Builds the kernel source `name` (a path relative to kernels/, "graph/hash.cl") for ctx's
 * device. The source is the one embedded at build time (kernels/embed.c); when the variable
 * GBGI_KERNEL_DIR names a folder, the file is read from <dir>/<name> instead and -I <dir> is
 * passed, so kernels can be edited without rebuilding gbgi (the folder path must not contain
 * spaces).
 *
 * The options are always "-cl-std=CL1.2", then "-Werror" when GBGI_CL_WERROR=1 (tests and CI
 * set it), then `options` (feature -D flags; may be NULL). A failed build logs the device, the
 * full options and the whole build log, and returns GB_KERNEL_BUILD; a non-empty log after a
 * successful build is shown at debug level.
 *
 * Built programs are cached as program binaries under $XDG_CACHE_HOME/gbgi (else
 * ~/.cache/gbgi), keyed by a hash of the source, the options, the device name, and the device,
 * driver and platform versions; GBGI_NO_CACHE=1 or GBGI_CL_BINARY_CACHE=0 switches the cache
 * off. On PoCL, which keeps its own cache of every build and of every compiled kernel (under
 * $POCL_CACHE_DIR, else $XDG_CACHE_HOME/pocl/kcache) and compiles all kernels of a program when
 * asked for its binary, binaries are only cached when GBGI_CL_BINARY_CACHE=1. A cache that cannot be
 * read or written only costs time (logged at debug level). *from_cache (may be NULL) says whether
 * the binary came from the cache. On success *out is a built program owned by the caller
 * (clReleaseProgram); on failure it is NULL. */
gb_status gb_cl_program_build(gb_cl_context *ctx, const char *name, const char *options, int *from_cache,
                              cl_program *out);

/* Creates a kernel by name from a built program. GB_OPENCL (logged, naming the kernel) on
 * failure. The caller releases it with clReleaseKernel. */
gb_status gb_cl_kernel_create(cl_program program, const char *name, cl_kernel *out);

/* Returns the embedded source of `name`, or NULL when there is none. */
const char *gb_cl_program_embedded_source(const char *name);

#endif
