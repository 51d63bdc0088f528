/* SPDX-License-Identifier: MIT */
#include "cl/launch.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cl/check.h"
#include "core/alloc.h"

struct gb_cl_profile {
    struct {
        char name[64];
        unsigned launches;
        double seconds;
    } row[64];
    int rows;
};

static void profile_add(gb_cl_context *ctx, cl_kernel k, cl_event ev)
{
    cl_ulong t0 = 0, t1 = 0;
    char name[64] = "?";
    if (clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_START, sizeof t0, &t0, NULL) != CL_SUCCESS ||
        clGetEventProfilingInfo(ev, CL_PROFILING_COMMAND_END, sizeof t1, &t1, NULL) != CL_SUCCESS)
        return;
    if (clGetKernelInfo(k, CL_KERNEL_FUNCTION_NAME, sizeof name, name, NULL) != CL_SUCCESS)
        strcpy(name, "?");
    gb_cl_profile *p = ctx->profile;
    int i = 0;
    while (i < p->rows && strcmp(p->row[i].name, name) != 0)
        i++;
    if (i == p->rows) {
        if (p->rows == (int)(sizeof p->row / sizeof p->row[0]))
            return;
        p->rows++;
        snprintf(p->row[i].name, sizeof p->row[i].name, "%s", name);
    }
    p->row[i].launches++;
    p->row[i].seconds += 1e-9 * (double)(t1 - t0);
}

gb_status gb_cl_launch(gb_cl_context *ctx, cl_kernel k, size_t n, size_t local)
{
    gb_status st = GB_OK;
    if (n == 0)
        return GB_OK;
    size_t global = (n + local - 1) / local * local;
    cl_event ev = NULL;
    GB_CL_TRY(clEnqueueNDRangeKernel(ctx->queue, k, 1, NULL, &global, &local, 0, NULL, ctx->profile ? &ev : NULL),
              st, fail);
    if (ev) {
        GB_CL_TRY(clWaitForEvents(1, &ev), st, fail);
        profile_add(ctx, k, ev);
    }
fail:
    if (ev)
        clReleaseEvent(ev);
    return st;
}

void gb_cl_profile_init(gb_cl_context *ctx)
{
    const char *e = getenv("GBGI_PROFILE");
    if (e && *e && strcmp(e, "0") != 0)
        ctx->profile = gb_calloc(1, sizeof *ctx->profile); /* NULL (no memory): no profile */
}

void gb_cl_profile_print(const gb_cl_context *ctx)
{
    const gb_cl_profile *p = ctx->profile;
    if (!p)
        return;
    double total = 0.0;
    for (int i = 0; i < p->rows; i++)
        total += p->row[i].seconds;
    fprintf(stderr, "kernel profile (GBGI_PROFILE; device time, each launch waited for)\n");
    fprintf(stderr, "%-24s %9s %10s %6s\n", "kernel", "launches", "seconds", "share");
    for (int i = 0; i < p->rows; i++)
        fprintf(stderr, "%-24s %9u %10.4f %5.1f%%\n", p->row[i].name, p->row[i].launches, p->row[i].seconds,
                total > 0.0 ? 100.0 * p->row[i].seconds / total : 0.0);
    fprintf(stderr, "%-24s %9s %10.4f\n", "total", "", total);
}
