/* SPDX-License-Identifier: MIT */
#ifndef GB_CL_BUFFER_H
#define GB_CL_BUFFER_H

#include <stddef.h>

#include "cl/device.h"

/* Creates a device buffer of size bytes (size 0 is rounded up to 4 bytes, since OpenCL refuses
 * empty buffers). It counts one fallible allocation first (gb_fault_tick()), so fault-injection
 * tests cover device memory too. Returns GB_DEVICE_OOM, logged, when the fault hook fires, when
 * size exceeds the device's CL_DEVICE_MAX_MEM_ALLOC_SIZE, or when the driver reports an
 * allocation failure; callers shrink their work and retry (DESIGN §7). host_ptr is passed to
 * clCreateBuffer (with CL_MEM_COPY_HOST_PTR in flags, for example). On success *out is a new
 * buffer counted in ctx->bytes_current/bytes_peak; release it with gb_cl_buffer_release(). */
gb_status gb_cl_buffer_create(gb_cl_context *ctx, cl_mem_flags flags, size_t size, void *host_ptr,
                              cl_mem *out);

/* gbgi's own flag for gb_cl_buffer_create (never passed to OpenCL): on a CPU device, a buffer of
 * 4 MiB or more lives in transparent huge pages (see buffer.c for when that pays). */
#define GB_CL_MEM_HUGE ((cl_mem_flags)1 << 62)

/* Releases a buffer made by gb_cl_buffer_create() and takes its size off the count. NULL does
 * nothing; *buf is set to NULL. */
void gb_cl_buffer_release(gb_cl_context *ctx, cl_mem *buf);

/* Blocking write/read of size bytes at offset 0. GB_OPENCL or GB_DEVICE_OOM, logged, on failure. */
gb_status gb_cl_buffer_write(gb_cl_context *ctx, cl_mem buf, size_t size, const void *src);
gb_status gb_cl_buffer_read(gb_cl_context *ctx, cl_mem buf, size_t size, void *dst);

/* Maps size bytes at offset 0 for writing only (the old contents are discarded), blocking; on
 * a device that shares host memory (PoCL) this is the buffer itself, so filling it costs one
 * copy instead of a host copy plus a transfer. Unmap with gb_cl_buffer_unmap() before any kernel
 * uses the buffer. size 0 maps nothing (*ptr = NULL, GB_OK). */
gb_status gb_cl_buffer_map_write(gb_cl_context *ctx, cl_mem buf, size_t size, void **ptr);
gb_status gb_cl_buffer_unmap(gb_cl_context *ctx, cl_mem buf, void *ptr);

/* Fills size bytes (a multiple of pattern_size, which is 1, 2, 4, 8 or 16) with a pattern. */
gb_status gb_cl_buffer_fill(gb_cl_context *ctx, cl_mem buf, const void *pattern, size_t pattern_size,
                            size_t size);

#endif
