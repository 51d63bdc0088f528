/* SPDX-License-Identifier: MIT */
#ifndef GB_CL_DEVICE_H
#define GB_CL_DEVICE_H

#include <stddef.h>
#include <stdio.h>

#include <CL/cl.h>

#include "core/status.h"

/* What gbgi needs to know about one OpenCL device (queried once). */
typedef struct gb_cl_device_info {
    unsigned platform_index, device_index; /* the P:D of `gbgi devices` */
    char name[256];
    char platform[256];      /* platform name */
    char vendor[128];
    char driver_version[128];
    char device_version[128];  /* "OpenCL 1.2 ..." */
    char c_version[128];       /* "OpenCL C 1.2 PoCL" */
    cl_device_type type;
    cl_uint compute_units;
    cl_ulong global_mem_bytes;
    cl_ulong max_alloc_bytes;
    size_t max_work_group_size;
    int has_int64_atomics; /* cl_khr_int64_base_atomics */
} gb_cl_device_info;

/* One device with its context and in-order command queue (profiling enabled), plus device-memory
 * accounting kept by host/cl/buffer.c. Created by gb_cl_context_create(), released by
 * gb_cl_context_destroy(). One per process part; not thread-safe. */
typedef struct gb_cl_profile gb_cl_profile; /* host/cl/launch.c */
typedef struct gb_cl_context {
    cl_platform_id platform;
    cl_device_id device;
    cl_context context;
    cl_command_queue queue;
    gb_cl_device_info info;
    size_t bytes_current; /* device bytes held through gb_cl_buffer_create() */
    size_t bytes_peak;    /* largest bytes_current seen (peak_device_bytes of a render) */
    gb_cl_profile *profile; /* per-kernel device times with GBGI_PROFILE, else NULL */
    int huge_pages;         /* GB_CL_MEM_HUGE buffers in huge pages: a CPU device, not GBGI_HUGE_PAGES=0 */
} gb_cl_context;

/* Returns a short name for a device type: "gpu", "cpu", "accelerator" or "other". */
const char *gb_cl_device_type_name(cl_device_type type);

/* Prints every platform and device to out, one device per line:
 *   P:D  name  type  CUs  global mem  max alloc  OpenCL C version  int64 atomics yes/no
 * Platforms without devices are noted and skipped. GB_NO_PLATFORM (with what to install) when
 * the ICD loader finds no platform, GB_NO_DEVICE when no platform has a device. */
gb_status gb_cl_device_list(FILE *out);

/* Finds the device that spec names and fills *info. spec is "P:D" (range-checked), "cpu",
 * "gpu", or a substring of the device name (case-insensitive); NULL or "" means the
 * GBGI_DEVICE variable if set, else the first GPU, else the first device of any type.
 * Returns GB_NO_PLATFORM, GB_NO_DEVICE (the message lists what exists) or GB_USAGE for a
 * malformed P:D. It does not check extensions. */
gb_status gb_cl_device_find(const char *spec, cl_platform_id *platform, cl_device_id *device,
                            gb_cl_device_info *info);

/* The device spec for rank local_rank of a node (issue 24: one device per rank): spec when it
 * is set (--device), else GBGI_DEVICE when set, else "P:D" of GPU number local_rank mod (the
 * GPUs there are), counted in `gbgi devices` order, else "" (no GPU: the default device, which
 * the ranks of a node share; also when there is no OpenCL platform, which the render then
 * reports as one process does). Writes it to out (size bytes). An OpenCL error (logged) when
 * a platform's devices cannot be listed. */
gb_status gb_cl_device_rank_spec(const char *spec, unsigned local_rank, char *out, size_t size);

/* Selects a device as gb_cl_device_find() does, checks that it has cl_khr_int64_base_atomics
 * (GB_MISSING_EXTENSION otherwise, naming the device and suggesting --device), and creates its
 * context and queue. On success *out owns them; release with gb_cl_context_destroy(). On failure
 * *out is NULL and the fault is logged. */
gb_status gb_cl_context_create(const char *spec, gb_cl_context **out);

/* Releases the queue and context (after clFinish). NULL does nothing. */
void gb_cl_context_destroy(gb_cl_context *ctx);

#endif
