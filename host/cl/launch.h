/* SPDX-License-Identifier: MIT */
#ifndef GB_CL_LAUNCH_H
#define GB_CL_LAUNCH_H

#include <stddef.h>

#include "cl/device.h"

/* Enqueues k over n work-items in groups of local (n padded up to a multiple of local: PoCL
 * has no non-uniform work-groups, so every kernel bounds-checks its id). n == 0 enqueues
 * nothing. When profiling is on (gb_cl_profile_init), each launch is waited for and its
 * device time added to the context's per-kernel table, printed on stderr when the context is
 * destroyed. */
gb_status gb_cl_launch(gb_cl_context *ctx, cl_kernel k, size_t n, size_t local);

/* Turns profiling on for ctx when GBGI_PROFILE is set (and not "0"); called once by
 * gb_cl_context_create(). */
void gb_cl_profile_init(gb_cl_context *ctx);

/* Prints the per-kernel profile (launches, device seconds, share) on stderr; nothing when
 * profiling is off. */
void gb_cl_profile_print(const gb_cl_context *ctx);

#endif
