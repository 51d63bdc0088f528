/* SPDX-License-Identifier: MIT */
/* Preloaded by tools/oclgrind-check.sh in front of Oclgrind's OpenCL runtime, so that Oclgrind
 * 21.10's --uninitialized check knows which bytes of a buffer are defined.
 *
 * That check keeps a shadow per buffer (which bytes are defined) and updates it on only three
 * events: a kernel's stores; a host write, which replaces the buffer's shadow by one as long as
 * the write, all defined, placed at the buffer's start whatever the write's offset; and a map
 * for writing, likewise. It misses the rest, and reports reads of data that was written:
 *   - a fill (clEnqueueFillBuffer) or a device-side copy (clEnqueueCopyBuffer) leaves the
 *     target's shadow as it was (undefined, for a new buffer);
 *   - after a host write or a map of part of a buffer, device stores past that part are
 *     dropped from the shadow, and the reads that follow are reported;
 *   - the shadow of a released buffer is never dropped, and Oclgrind gives a released buffer's
 *     number to the next new buffer, which inherits the old shadow, its size and contents:
 *     reads past the old size are reported, bytes the old buffer defined count as defined.
 * (Each was seen in gbgi's kernels: gb_scan_tile read its tile sums "uninitialised" after an
 * earlier scan's buffers were released; gb_gbgi_refine_flags read counts that a fill zeroed.)
 *
 * So here: every buffer keeps an extra reference, so that none is released before the process
 * ends and each new one gets a fresh, wholly undefined shadow; a write of part of a buffer, a
 * fill and a copy are done by small kernels (gb_shadow_copy, gb_shadow_fill), whose stores the
 * check follows byte by byte, from a staging buffer the host writes whole; a map for writing is
 * made for reading and writing (the check leaves the shadow alone then), and at the unmap the
 * mapped bytes are written back the same way. The tests' sizes under Oclgrind are small, so
 * holding every buffer costs little memory. Every API call keeps its meaning: the wait lists
 * and events are those of the replacing commands, and blocking calls block. */
#define _GNU_SOURCE
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

typedef cl_mem (*create_buffer_fn)(cl_context, cl_mem_flags, size_t, void *, cl_int *);
typedef cl_int (*write_buffer_fn)(cl_command_queue, cl_mem, cl_bool, size_t, size_t, const void *, cl_uint,
                                  const cl_event *, cl_event *);
typedef cl_int (*fill_buffer_fn)(cl_command_queue, cl_mem, const void *, size_t, size_t, size_t, cl_uint,
                                 const cl_event *, cl_event *);
typedef cl_int (*copy_buffer_fn)(cl_command_queue, cl_mem, cl_mem, size_t, size_t, size_t, cl_uint,
                                 const cl_event *, cl_event *);
typedef void *(*map_buffer_fn)(cl_command_queue, cl_mem, cl_bool, cl_map_flags, size_t, size_t, cl_uint,
                               const cl_event *, cl_event *, cl_int *);
typedef cl_int (*unmap_fn)(cl_command_queue, cl_mem, void *, cl_uint, const cl_event *, cl_event *);

/* The next definition of an OpenCL entry point: Oclgrind's runtime. */
static void *next_fn(const char *name) { return dlsym(RTLD_NEXT, name); }

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

/* The helper kernels of each context (contexts live on: their buffers are never released). */
#define MAX_CONTEXTS 256
static struct helper {
    cl_context context;
    cl_kernel copy, fill;
} helpers[MAX_CONTEXTS];
static int num_helpers;

#define BYTES_PER_ITEM 16u
static const char *helper_source =
    "__kernel void gb_shadow_copy(__global const uchar *src, ulong src_off, __global uchar *dst, ulong dst_off,\n"
    "                             ulong n)\n"
    "{\n"
    "    ulong i = get_global_id(0) * 16;\n"
    "    for (ulong j = i; j < i + 16 && j < n; j++)\n"
    "        dst[dst_off + j] = src[src_off + j];\n"
    "}\n"
    "__kernel void gb_shadow_fill(__global uchar *dst, ulong off, __global const uchar *pattern, ulong size,\n"
    "                             ulong n)\n"
    "{\n"
    "    ulong i = get_global_id(0) * 16;\n"
    "    for (ulong j = i; j < i + 16 && j < n; j++)\n"
    "        dst[off + j] = pattern[j % size];\n"
    "}\n";

/* The helper kernels of queue's context, built on first use; NULL when they cannot be. */
static struct helper *helper_for(cl_command_queue queue)
{
    cl_context context = NULL;
    if (clGetCommandQueueInfo(queue, CL_QUEUE_CONTEXT, sizeof context, &context, NULL) != CL_SUCCESS)
        return NULL;
    struct helper *h = NULL;
    pthread_mutex_lock(&lock);
    for (int i = 0; i < num_helpers && !h; i++)
        if (helpers[i].context == context)
            h = &helpers[i];
    if (!h && num_helpers < MAX_CONTEXTS) {
        cl_int err = CL_SUCCESS;
        cl_program prog = clCreateProgramWithSource(context, 1, &helper_source, NULL, &err);
        if (err == CL_SUCCESS && clBuildProgram(prog, 0, NULL, "", NULL, NULL) == CL_SUCCESS) {
            struct helper made = {context, clCreateKernel(prog, "gb_shadow_copy", &err), NULL};
            if (err == CL_SUCCESS)
                made.fill = clCreateKernel(prog, "gb_shadow_fill", &err);
            if (err == CL_SUCCESS && clRetainContext(context) == CL_SUCCESS) {
                helpers[num_helpers] = made;
                h = &helpers[num_helpers++];
            }
        }
        if (prog)
            clReleaseProgram(prog); /* the kernels hold it */
    }
    pthread_mutex_unlock(&lock);
    return h;
}

static cl_int launch(cl_command_queue queue, cl_kernel k, size_t n, cl_uint nwait, const cl_event *wait,
                     cl_event *event)
{
    size_t global = (n + BYTES_PER_ITEM - 1) / BYTES_PER_ITEM;
    if (global == 0) /* nothing to move: a marker keeps the wait list and the event */
        return clEnqueueMarkerWithWaitList(queue, nwait, wait, event);
    return clEnqueueNDRangeKernel(queue, k, 1, NULL, &global, NULL, nwait, wait, event);
}

/* Copies n bytes from src + src_off to dst + dst_off with gb_shadow_copy. Serialised: the
 * kernel's arguments are shared. */
static cl_int device_copy(cl_command_queue queue, cl_mem src, size_t src_off, cl_mem dst, size_t dst_off, size_t n,
                          cl_uint nwait, const cl_event *wait, cl_event *event)
{
    struct helper *h = helper_for(queue);
    if (!h)
        return CL_OUT_OF_RESOURCES;
    cl_ulong so = src_off, dof = dst_off, len = n;
    pthread_mutex_lock(&lock);
    cl_int err = clSetKernelArg(h->copy, 0, sizeof src, &src);
    err = err ? err : clSetKernelArg(h->copy, 1, sizeof so, &so);
    err = err ? err : clSetKernelArg(h->copy, 2, sizeof dst, &dst);
    err = err ? err : clSetKernelArg(h->copy, 3, sizeof dof, &dof);
    err = err ? err : clSetKernelArg(h->copy, 4, sizeof len, &len);
    err = err ? err : launch(queue, h->copy, n, nwait, wait, event);
    pthread_mutex_unlock(&lock);
    return err;
}

/* A new buffer holding a copy of size bytes at data, defined for the check (a whole-buffer
 * host write); it is never released (see above). */
static cl_mem staging(cl_command_queue queue, const void *data, size_t size, cl_int *err)
{
    cl_context context = NULL;
    *err = clGetCommandQueueInfo(queue, CL_QUEUE_CONTEXT, sizeof context, &context, NULL);
    if (*err != CL_SUCCESS)
        return NULL;
    create_buffer_fn create = (create_buffer_fn)next_fn("clCreateBuffer");
    return create(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, size ? size : 1, (void *)data, err);
}

/* Writes size bytes at ptr to buf + offset through a staging buffer and gb_shadow_copy. */
static cl_int staged_write(cl_command_queue queue, cl_mem buf, cl_bool blocking, size_t offset, size_t size,
                           const void *ptr, cl_uint nwait, const cl_event *wait, cl_event *event)
{
    cl_int err = CL_SUCCESS;
    cl_mem src = staging(queue, ptr, size, &err);
    if (err != CL_SUCCESS)
        return err;
    err = device_copy(queue, src, 0, buf, offset, size, nwait, wait, event);
    return err == CL_SUCCESS && blocking ? clFinish(queue) : err;
}

CL_API_ENTRY cl_mem CL_API_CALL clCreateBuffer(cl_context context, cl_mem_flags flags, size_t size, void *host_ptr,
                                               cl_int *errcode_ret)
{
    create_buffer_fn next = (create_buffer_fn)next_fn("clCreateBuffer");
    cl_mem buf = next(context, flags, size, host_ptr, errcode_ret);
    if (buf && clRetainMemObject(buf) != CL_SUCCESS) {
        clReleaseMemObject(buf);
        if (errcode_ret)
            *errcode_ret = CL_OUT_OF_RESOURCES;
        return NULL;
    }
    return buf;
}

CL_API_ENTRY cl_int CL_API_CALL clEnqueueWriteBuffer(cl_command_queue queue, cl_mem buf, cl_bool blocking,
                                                     size_t offset, size_t size, const void *ptr, cl_uint nwait,
                                                     const cl_event *wait, cl_event *event)
{
    size_t whole = 0;
    cl_int err = clGetMemObjectInfo(buf, CL_MEM_SIZE, sizeof whole, &whole, NULL);
    if (err == CL_SUCCESS && (offset != 0 || size != whole) && offset <= whole && size <= whole - offset)
        return staged_write(queue, buf, blocking, offset, size, ptr, nwait, wait, event);
    write_buffer_fn next = (write_buffer_fn)next_fn("clEnqueueWriteBuffer");
    return next(queue, buf, blocking, offset, size, ptr, nwait, wait, event);
}

CL_API_ENTRY cl_int CL_API_CALL clEnqueueFillBuffer(cl_command_queue queue, cl_mem buf, const void *pattern,
                                                    size_t pattern_size, size_t offset, size_t size, cl_uint nwait,
                                                    const cl_event *wait, cl_event *event)
{
    size_t whole = 0;
    cl_int err = clGetMemObjectInfo(buf, CL_MEM_SIZE, sizeof whole, &whole, NULL);
    struct helper *h = err == CL_SUCCESS ? helper_for(queue) : NULL;
    if (!h || pattern_size == 0 || offset > whole || size > whole - offset) {
        fill_buffer_fn next = (fill_buffer_fn)next_fn("clEnqueueFillBuffer");
        return next(queue, buf, pattern, pattern_size, offset, size, nwait, wait, event);
    }
    cl_mem pat = staging(queue, pattern, pattern_size, &err);
    if (err != CL_SUCCESS)
        return err;
    cl_ulong off = offset, psize = pattern_size, len = size;
    pthread_mutex_lock(&lock);
    err = clSetKernelArg(h->fill, 0, sizeof buf, &buf);
    err = err ? err : clSetKernelArg(h->fill, 1, sizeof off, &off);
    err = err ? err : clSetKernelArg(h->fill, 2, sizeof pat, &pat);
    err = err ? err : clSetKernelArg(h->fill, 3, sizeof psize, &psize);
    err = err ? err : clSetKernelArg(h->fill, 4, sizeof len, &len);
    err = err ? err : launch(queue, h->fill, size, nwait, wait, event);
    pthread_mutex_unlock(&lock);
    return err;
}

CL_API_ENTRY cl_int CL_API_CALL clEnqueueCopyBuffer(cl_command_queue queue, cl_mem src, cl_mem dst, size_t src_offset,
                                                    size_t dst_offset, size_t size, cl_uint nwait,
                                                    const cl_event *wait, cl_event *event)
{
    size_t src_size = 0, dst_size = 0;
    if (clGetMemObjectInfo(src, CL_MEM_SIZE, sizeof src_size, &src_size, NULL) != CL_SUCCESS ||
        clGetMemObjectInfo(dst, CL_MEM_SIZE, sizeof dst_size, &dst_size, NULL) != CL_SUCCESS ||
        src_offset > src_size || size > src_size - src_offset || dst_offset > dst_size ||
        size > dst_size - dst_offset) {
        copy_buffer_fn next = (copy_buffer_fn)next_fn("clEnqueueCopyBuffer");
        return next(queue, src, dst, src_offset, dst_offset, size, nwait, wait, event);
    }
    return device_copy(queue, src, src_offset, dst, dst_offset, size, nwait, wait, event);
}

/* Buffers mapped for writing, until their unmap. */
#define MAX_MAPS 1024
static struct mapping {
    cl_mem buf;
    void *ptr;
    size_t offset, size;
} maps[MAX_MAPS];
static int num_maps;

CL_API_ENTRY void *CL_API_CALL clEnqueueMapBuffer(cl_command_queue queue, cl_mem buf, cl_bool blocking,
                                                  cl_map_flags flags, size_t offset, size_t size, cl_uint nwait,
                                                  const cl_event *wait, cl_event *event, cl_int *errcode_ret)
{
    map_buffer_fn next = (map_buffer_fn)next_fn("clEnqueueMapBuffer");
    int writes = (flags & (CL_MAP_WRITE | CL_MAP_WRITE_INVALIDATE_REGION)) != 0;
    pthread_mutex_lock(&lock);
    int room = num_maps < MAX_MAPS;
    pthread_mutex_unlock(&lock);
    if (!writes || !room)
        return next(queue, buf, blocking, flags, offset, size, nwait, wait, event, errcode_ret);
    cl_int err = CL_SUCCESS;
    void *ptr = next(queue, buf, blocking, CL_MAP_READ | CL_MAP_WRITE, offset, size, nwait, wait, event, &err);
    if (errcode_ret)
        *errcode_ret = err;
    if (ptr) {
        pthread_mutex_lock(&lock);
        maps[num_maps++] = (struct mapping){buf, ptr, offset, size};
        pthread_mutex_unlock(&lock);
    }
    return ptr;
}

CL_API_ENTRY cl_int CL_API_CALL clEnqueueUnmapMemObject(cl_command_queue queue, cl_mem mem, void *ptr, cl_uint nwait,
                                                        const cl_event *wait, cl_event *event)
{
    unmap_fn next = (unmap_fn)next_fn("clEnqueueUnmapMemObject");
    struct mapping m = {NULL, NULL, 0, 0};
    pthread_mutex_lock(&lock);
    for (int i = 0; i < num_maps; i++)
        if (maps[i].buf == mem && maps[i].ptr == ptr) {
            m = maps[i];
            maps[i] = maps[--num_maps];
            break;
        }
    pthread_mutex_unlock(&lock);
    if (!m.buf)
        return next(queue, mem, ptr, nwait, wait, event);
    /* The mapped bytes as the host left them, written back after the unmap. */
    cl_int err = nwait ? clWaitForEvents(nwait, wait) : clFinish(queue);
    void *copy = err == CL_SUCCESS ? malloc(m.size ? m.size : 1) : NULL;
    if (!copy)
        return err != CL_SUCCESS ? err : CL_OUT_OF_HOST_MEMORY;
    memcpy(copy, ptr, m.size);
    err = next(queue, mem, ptr, 0, NULL, NULL);
    if (err == CL_SUCCESS)
        err = clEnqueueWriteBuffer(queue, mem, CL_TRUE, m.offset, m.size, copy, 0, NULL, event);
    free(copy);
    return err;
}
