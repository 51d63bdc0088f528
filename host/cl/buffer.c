/* SPDX-License-Identifier: MIT */
#include "cl/buffer.h"

#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "cl/check.h"
#include "core/alloc.h"
#include "core/log.h"

/* On a CPU device (PoCL), device memory is host memory, and a fresh buffer costs a page fault
 * per 4 KiB page on first touch: 17% of a small gbgi render (perf). Large buffers asked for with
 * GB_CL_MEM_HUGE are therefore allocated here, 2 MiB-aligned with transparent huge pages
 * requested (madvise), and handed to the device with CL_MEM_USE_HOST_PTR; the destructor
 * callback frees them. Not for every buffer: physically contiguous memory made the former radix
 * scatter's 256 write streams, a power-of-two apart for uniform keys, fall into the same cache
 * sets (gbgi bench kernels: csr_build 36 → 9 M items/s). GBGI_HUGE_PAGES=0 turns it off. */
#define HUGE_PAGE_BYTES ((size_t)2 << 20)
#define HUGE_MIN_BYTES ((size_t)4 << 20)

static int huge_alloc(size_t size, void **out)
{
    size_t rounded = (size + HUGE_PAGE_BYTES - 1) / HUGE_PAGE_BYTES * HUGE_PAGE_BYTES;
    *out = NULL;
    if (posix_memalign(out, HUGE_PAGE_BYTES, rounded) != 0) {
        *out = NULL;
        return 0;
    }
#ifdef MADV_HUGEPAGE
    madvise(*out, rounded, MADV_HUGEPAGE); /* advice only: without THP the buffer works as before */
#endif
    return 1;
}

static void CL_CALLBACK huge_free(cl_mem buf, void *user)
{
    (void)buf;
    free(user);
}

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
    void *huge = NULL;
    int want_huge = (flags & GB_CL_MEM_HUGE) != 0 && !(flags & (CL_MEM_USE_HOST_PTR | CL_MEM_ALLOC_HOST_PTR)) &&
                    ctx->huge_pages && size >= HUGE_MIN_BYTES;
    flags &= ~GB_CL_MEM_HUGE;
    if (want_huge) {
        if (!huge_alloc(size, &huge))
            return gb_errorf(GB_DEVICE_OOM, "device buffer of %zu bytes: out of host memory", size);
        if (flags & CL_MEM_COPY_HOST_PTR) {
            memcpy(huge, host_ptr, size);
            flags &= ~(cl_mem_flags)CL_MEM_COPY_HOST_PTR;
        }
    }
    if (huge) {
        GB_CL_TRY_PAR(*out = clCreateBuffer(ctx->context, flags | CL_MEM_USE_HOST_PTR, size, huge, &err), err, st,
                      fail);
        cl_int e2 = clSetMemObjectDestructorCallback(*out, huge_free, huge);
        if (e2 != CL_SUCCESS) {
            clReleaseMemObject(*out); /* nothing was enqueued on it: the memory is free to go */
            st = gb_cl_report(e2, __FILE__, __LINE__, "clSetMemObjectDestructorCallback");
            goto fail;
        }
    } else {
        GB_CL_TRY_PAR(*out = clCreateBuffer(ctx->context, flags, size, host_ptr, &err), err, st, fail);
    }
    ctx->bytes_current += size;
    if (ctx->bytes_current > ctx->bytes_peak)
        ctx->bytes_peak = ctx->bytes_current;
    return GB_OK;
fail:
    free(huge);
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
