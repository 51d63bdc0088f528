/* SPDX-License-Identifier: MIT */
#include "cl/buffer.h"

#include "cl/check.h"
#include "core/alloc.h"
#include "core/log.h"

gb_status gb_cl_buffer_create(gb_cl_context *ctx, cl_mem_flags flags, size_t size, void *host_ptr,
                              cl_mem *out)
{
    gb_status st = GB_OK;
    cl_int err = CL_SUCCESS;
    *out = NULL;
    if (size == 0)
        size = 4;
    if (gb_fault_tick())
        return gb_errorf(GB_DEVICE_OOM, "device buffer of %zu bytes: injected allocation failure", size);
    if ((cl_ulong)size > ctx->info.max_alloc_bytes)
        return gb_errorf(GB_DEVICE_OOM, "device buffer of %zu bytes exceeds the largest allocation of %s (%llu bytes)",
                         size, ctx->info.name, (unsigned long long)ctx->info.max_alloc_bytes);
    GB_CL_TRY_PAR(*out = clCreateBuffer(ctx->context, flags, size, host_ptr, &err), err, st, fail);
    ctx->bytes_current += size;
    if (ctx->bytes_current > ctx->bytes_peak)
        ctx->bytes_peak = ctx->bytes_current;
    return GB_OK;
fail:
    *out = NULL;
    return st;
}

void gb_cl_buffer_release(gb_cl_context *ctx, cl_mem *buf)
{
    if (!buf || !*buf)
        return;
    size_t size = 0;
    if (clGetMemObjectInfo(*buf, CL_MEM_SIZE, sizeof size, &size, NULL) == CL_SUCCESS && size <= ctx->bytes_current)
        ctx->bytes_current -= size;
    clReleaseMemObject(*buf);
    *buf = NULL;
}

gb_status gb_cl_buffer_write(gb_cl_context *ctx, cl_mem buf, size_t size, const void *src)
{
    gb_status st = GB_OK;
    if (size == 0)
        return GB_OK;
    GB_CL_TRY(clEnqueueWriteBuffer(ctx->queue, buf, CL_TRUE, 0, size, src, 0, NULL, NULL), st, fail);
fail:
    return st;
}

gb_status gb_cl_buffer_map_write(gb_cl_context *ctx, cl_mem buf, size_t size, void **ptr)
{
    gb_status st = GB_OK;
    cl_int err = CL_SUCCESS;
    *ptr = NULL;
    if (size == 0)
        return GB_OK;
    GB_CL_TRY_PAR(*ptr = clEnqueueMapBuffer(ctx->queue, buf, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, size, 0, NULL,
                                            NULL, &err),
                  err, st, fail);
fail:
    return st;
}

gb_status gb_cl_buffer_unmap(gb_cl_context *ctx, cl_mem buf, void *ptr)
{
    gb_status st = GB_OK;
    if (!ptr)
        return GB_OK;
    GB_CL_TRY(clEnqueueUnmapMemObject(ctx->queue, buf, ptr, 0, NULL, NULL), st, fail);
fail:
    return st;
}

gb_status gb_cl_buffer_read(gb_cl_context *ctx, cl_mem buf, size_t size, void *dst)
{
    gb_status st = GB_OK;
    if (size == 0)
        return GB_OK;
    GB_CL_TRY(clEnqueueReadBuffer(ctx->queue, buf, CL_TRUE, 0, size, dst, 0, NULL, NULL), st, fail);
fail:
    return st;
}

gb_status gb_cl_buffer_fill(gb_cl_context *ctx, cl_mem buf, const void *pattern, size_t pattern_size,
                            size_t size)
{
    gb_status st = GB_OK;
    if (size == 0)
        return GB_OK;
    GB_CL_TRY(clEnqueueFillBuffer(ctx->queue, buf, pattern, pattern_size, 0, size, 0, NULL, NULL), st, fail);
fail:
    return st;
}
