/* SPDX-License-Identifier: MIT */
/* Preloaded by tools/oclgrind-check.sh in front of Oclgrind's OpenCL runtime, so that Oclgrind
 * 21.10's --uninitialized check knows which bytes of a buffer are defined.
 *
 * That check keeps a shadow per buffer (which bytes are defined) and updates it on only three
 * events: a kernel's stores; a host write, which replaces the buffer's shadow by one as long as
 * the write, all defined, placed at the buffer's start whatever the write's offset; and a map
 * for writing, likewise. It misses the rest, and then reports reads of data that was written:
 *   - a fill (clEnqueueFillBuffer) or a device-side copy (clEnqueueCopyBuffer) leaves the
 *     target's shadow as it was: undefined, for a new buffer (seen: gb_bench_copy copying a
 *     filled buffer, gb_gbgi_refine_flags reading counts a fill had zeroed);
 *   - the shadow of a released buffer is never dropped, and Oclgrind gives a released buffer's
 *     number to the next new buffer, which inherits the old shadow, its size and contents:
 *     reads past the old size are reported, bytes the old buffer defined count as defined
 *     (seen: an in-place gb_cl_scan after another one read its tile sums "uninitialised" in
 *     gb_scan_tile although gb_scan_reduce had just written them);
 *   - after a host write or a map of the first part of a buffer, device stores past that part
 *     are dropped from the shadow, and a read of them is reported (gbgi's kernels read only
 *     what the host wrote there; nothing here corrects that case).
 * So here every buffer keeps an extra reference, so that none is released before the process
 * ends and each new one gets a fresh, wholly undefined shadow; and a fill and a copy are done
 * by small kernels (gb_shadow_fill, gb_shadow_copy), whose stores the check follows byte by
 * byte, the fill's pattern from a staging buffer that the host writes whole. The tests' sizes
 * under Oclgrind are small, so holding every buffer costs little memory. Each call keeps its
 * meaning: the wait list and the event are those of the kernel that replaces it. */
#define _GNU_SOURCE
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include <dlfcn.h>
#include <pthread.h>

typedef cl_mem (*create_buffer_fn)(cl_context, cl_mem_flags, size_t, void *, cl_int *);
typedef cl_int (*fill_buffer_fn)(cl_command_queue, cl_mem, const void *, size_t, size_t, size_t, cl_uint,
                                 const cl_event *, cl_event *);
typedef cl_int (*copy_buffer_fn)(cl_command_queue, cl_mem, cl_mem, size_t, size_t, size_t, cl_uint,
                                 const cl_event *, cl_event *);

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

/* Each work-item of the helpers moves 16 bytes (BYTES_PER_ITEM, spelt out in the source). */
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

/* Runs helper kernel k (both take: a buffer, an offset, a buffer, an offset or size, a byte
 * count n) over n bytes, with the caller's wait list and event. Serialised: the kernels'
 * arguments are shared. */
static cl_int run_helper(cl_command_queue queue, cl_kernel k, cl_mem a, cl_ulong x, cl_mem b, cl_ulong y, size_t n,
                         cl_uint nwait, const cl_event *wait, cl_event *event)
{
    cl_ulong len = n;
    size_t global = (n + BYTES_PER_ITEM - 1) / BYTES_PER_ITEM;
    pthread_mutex_lock(&lock);
    cl_int err = clSetKernelArg(k, 0, sizeof a, &a);
    err = err ? err : clSetKernelArg(k, 1, sizeof x, &x);
    err = err ? err : clSetKernelArg(k, 2, sizeof b, &b);
    err = err ? err : clSetKernelArg(k, 3, sizeof y, &y);
    err = err ? err : clSetKernelArg(k, 4, sizeof len, &len);
    if (!err) /* with nothing to move, a marker keeps the wait list and the event */
        err = global ? clEnqueueNDRangeKernel(queue, k, 1, NULL, &global, NULL, nwait, wait, event)
                     : clEnqueueMarkerWithWaitList(queue, nwait, wait, event);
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

CL_API_ENTRY cl_int CL_API_CALL clEnqueueFillBuffer(cl_command_queue queue, cl_mem buf, const void *pattern,
                                                    size_t pattern_size, size_t offset, size_t size, cl_uint nwait,
                                                    const cl_event *wait, cl_event *event)
{
    size_t whole = 0;
    cl_int err = clGetMemObjectInfo(buf, CL_MEM_SIZE, sizeof whole, &whole, NULL);
    struct helper *h = NULL;
    /* Anything the call would refuse goes to it as it is. */
    if (err != CL_SUCCESS || pattern_size == 0 || offset % pattern_size || size % pattern_size || offset > whole ||
        size > whole - offset || !(h = helper_for(queue))) {
        fill_buffer_fn next = (fill_buffer_fn)next_fn("clEnqueueFillBuffer");
        return next(queue, buf, pattern, pattern_size, offset, size, nwait, wait, event);
    }
    cl_mem pat = staging(queue, pattern, pattern_size, &err);
    if (err != CL_SUCCESS)
        return err;
    return run_helper(queue, h->fill, buf, offset, pat, pattern_size, size, nwait, wait, event);
}

CL_API_ENTRY cl_int CL_API_CALL clEnqueueCopyBuffer(cl_command_queue queue, cl_mem src, cl_mem dst, size_t src_offset,
                                                    size_t dst_offset, size_t size, cl_uint nwait,
                                                    const cl_event *wait, cl_event *event)
{
    size_t src_size = 0, dst_size = 0;
    struct helper *h = NULL;
    /* Anything the call would refuse (out of range, overlapping) goes to it as it is. */
    if (clGetMemObjectInfo(src, CL_MEM_SIZE, sizeof src_size, &src_size, NULL) != CL_SUCCESS ||
        clGetMemObjectInfo(dst, CL_MEM_SIZE, sizeof dst_size, &dst_size, NULL) != CL_SUCCESS ||
        src_offset > src_size || size > src_size - src_offset || dst_offset > dst_size ||
        size > dst_size - dst_offset ||
        (src == dst && src_offset < dst_offset + size && dst_offset < src_offset + size) ||
        !(h = helper_for(queue))) {
        copy_buffer_fn next = (copy_buffer_fn)next_fn("clEnqueueCopyBuffer");
        return next(queue, src, dst, src_offset, dst_offset, size, nwait, wait, event);
    }
    return run_helper(queue, h->copy, src, src_offset, dst, dst_offset, size, nwait, wait, event);
}
