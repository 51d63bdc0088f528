/* SPDX-License-Identifier: MIT */
#include "cl/device.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "cl/check.h"
#include "cl/launch.h"
#include "core/alloc.h"
#include "core/log.h"

#define MAX_PLATFORMS 16
#define MAX_DEVICES 64
#define INSTALL_HINT "install an OpenCL driver, e.g. `apt-get install pocl-opencl-icd` for the CPU"

const char *gb_cl_device_type_name(cl_device_type type)
{
    if (type & CL_DEVICE_TYPE_GPU)
        return "gpu";
    if (type & CL_DEVICE_TYPE_CPU)
        return "cpu";
    if (type & CL_DEVICE_TYPE_ACCELERATOR)
        return "accelerator";
    return "other";
}

/* Lists the platforms; CL_PLATFORM_NOT_FOUND_KHR (-1001) or zero platforms mean none installed. */
static gb_status get_platforms(cl_platform_id *ids, cl_uint *count)
{
    cl_uint n = 0;
    cl_int err = clGetPlatformIDs(MAX_PLATFORMS, ids, &n);
    if (err == -1001 || (err == CL_SUCCESS && n == 0))
        return gb_errorf(GB_NO_PLATFORM, "no OpenCL platform found: %s", INSTALL_HINT);
    if (err != CL_SUCCESS)
        return gb_cl_report(err, __FILE__, __LINE__, "clGetPlatformIDs");
    *count = n < MAX_PLATFORMS ? n : MAX_PLATFORMS;
    return GB_OK;
}

/* Devices of one platform; a platform with none gives count 0 (not an error, as in clpeak). */
static gb_status get_devices(cl_platform_id p, cl_device_id *ids, cl_uint *count)
{
    cl_uint n = 0;
    cl_int err = clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, MAX_DEVICES, ids, &n);
    if (err == CL_DEVICE_NOT_FOUND) {
        *count = 0;
        return GB_OK;
    }
    if (err != CL_SUCCESS)
        return gb_cl_report(err, __FILE__, __LINE__, "clGetDeviceIDs");
    *count = n < MAX_DEVICES ? n : MAX_DEVICES;
    return GB_OK;
}

static void trim(char *s)
{
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
}

static gb_status query_info(cl_platform_id p, cl_device_id d, unsigned pi, unsigned di,
                            gb_cl_device_info *info)
{
    gb_status st = GB_OK;
    char *ext = NULL;
    size_t ext_size = 0;
    memset(info, 0, sizeof *info);
    info->platform_index = pi;
    info->device_index = di;
    GB_CL_TRY(clGetPlatformInfo(p, CL_PLATFORM_NAME, sizeof info->platform, info->platform, NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_NAME, sizeof info->name, info->name, NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_VENDOR, sizeof info->vendor, info->vendor, NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DRIVER_VERSION, sizeof info->driver_version, info->driver_version, NULL),
              st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_VERSION, sizeof info->device_version, info->device_version, NULL),
              st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_OPENCL_C_VERSION, sizeof info->c_version, info->c_version, NULL),
              st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof info->type, &info->type, NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof info->compute_units, &info->compute_units,
                              NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof info->global_mem_bytes,
                              &info->global_mem_bytes, NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof info->max_alloc_bytes,
                              &info->max_alloc_bytes, NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_MAX_WORK_GROUP_SIZE, sizeof info->max_work_group_size,
                              &info->max_work_group_size, NULL), st, done);
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_EXTENSIONS, 0, NULL, &ext_size), st, done);
    ext = gb_malloc(ext_size + 1);
    if (!ext) {
        st = gb_errorf(GB_NOMEM, "out of host memory querying device extensions");
        goto done;
    }
    GB_CL_TRY(clGetDeviceInfo(d, CL_DEVICE_EXTENSIONS, ext_size, ext, NULL), st, done);
    ext[ext_size] = '\0';
    info->has_int64_atomics = strstr(ext, "cl_khr_int64_base_atomics") != NULL;
    trim(info->name);
    trim(info->platform);
    trim(info->c_version);
done:
    gb_free(ext);
    return st;
}

gb_status gb_cl_device_list(FILE *out)
{
    cl_platform_id plats[MAX_PLATFORMS];
    cl_uint np = 0, total = 0;
    gb_status st = get_platforms(plats, &np);
    if (st != GB_OK)
        return st;
    fprintf(out, "%-5s %-44s %-5s %4s %10s %10s %-22s %s\n", "P:D", "name", "type", "CUs", "global",
            "max alloc", "OpenCL C", "int64 atomics");
    for (cl_uint p = 0; p < np; p++) {
        cl_device_id devs[MAX_DEVICES];
        cl_uint nd = 0;
        if ((st = get_devices(plats[p], devs, &nd)) != GB_OK)
            return st;
        if (nd == 0) {
            char pname[256] = "";
            if (clGetPlatformInfo(plats[p], CL_PLATFORM_NAME, sizeof pname, pname, NULL) != CL_SUCCESS)
                pname[0] = '\0';
            fprintf(out, "# platform %u (%s) has no devices\n", p, pname);
            continue;
        }
        for (cl_uint d = 0; d < nd; d++) {
            gb_cl_device_info info;
            if ((st = query_info(plats[p], devs[d], p, d, &info)) != GB_OK)
                return st;
            char pd[32];
            snprintf(pd, sizeof pd, "%u:%u", p, d);
            fprintf(out, "%-5s %-44.44s %-5s %4u %7.1f GiB %6.1f GiB %-22.22s %s\n", pd, info.name,
                    gb_cl_device_type_name(info.type), info.compute_units,
                    (double)info.global_mem_bytes / (1024.0 * 1024.0 * 1024.0),
                    (double)info.max_alloc_bytes / (1024.0 * 1024.0 * 1024.0), info.c_version,
                    info.has_int64_atomics ? "yes" : "no");
            total++;
        }
    }
    if (total == 0)
        return gb_errorf(GB_NO_DEVICE, "no OpenCL device found on %u platform(s): %s", (unsigned)np,
                         INSTALL_HINT);
    return GB_OK;
}

static int contains_nocase(const char *hay, const char *needle)
{
    size_t n = strlen(needle);
    for (; *hay; hay++) {
        size_t i = 0;
        while (i < n && hay[i] && tolower((unsigned char)hay[i]) == tolower((unsigned char)needle[i]))
            i++;
        if (i == n)
            return 1;
    }
    return n == 0;
}

/* Parses "P:D"; returns 1 and the indices when spec has that form. */
static int parse_pd(const char *spec, unsigned *p, unsigned *d)
{
    char *end = NULL;
    if (!isdigit((unsigned char)spec[0]))
        return 0;
    unsigned long a = strtoul(spec, &end, 10);
    if (*end != ':' || !isdigit((unsigned char)end[1]))
        return 0;
    unsigned long b = strtoul(end + 1, &end, 10);
    if (*end != '\0')
        return 0;
    *p = (unsigned)a;
    *d = (unsigned)b;
    return 1;
}

/* spec when it is set, else GBGI_DEVICE when that is, else NULL. */
static const char *spec_or_env(const char *spec)
{
    if (spec && *spec)
        return spec;
    const char *env = getenv("GBGI_DEVICE");
    return env && *env ? env : NULL;
}

gb_status gb_cl_device_find(const char *spec, cl_platform_id *platform, cl_device_id *device,
                            gb_cl_device_info *info)
{
    cl_platform_id plats[MAX_PLATFORMS];
    cl_uint np = 0;
    spec = spec_or_env(spec);
    gb_status st = get_platforms(plats, &np);
    if (st != GB_OK)
        return st;
    unsigned want_p = 0, want_d = 0;
    int by_index = spec && parse_pd(spec, &want_p, &want_d);
    int want_gpu = spec && strcmp(spec, "gpu") == 0;
    int want_cpu = spec && strcmp(spec, "cpu") == 0;
    /* Default: first GPU, else first device. Pass 0 looks for a GPU, pass 1 for anything. */
    for (int pass = 0; pass < 2; pass++) {
        unsigned total = 0;
        for (cl_uint p = 0; p < np; p++) {
            cl_device_id devs[MAX_DEVICES];
            cl_uint nd = 0;
            if ((st = get_devices(plats[p], devs, &nd)) != GB_OK)
                return st;
            for (cl_uint d = 0; d < nd; d++) {
                gb_cl_device_info di;
                total++;
                if ((st = query_info(plats[p], devs[d], p, d, &di)) != GB_OK)
                    return st;
                int match;
                if (by_index)
                    match = p == want_p && d == want_d;
                else if (want_gpu)
                    match = (di.type & CL_DEVICE_TYPE_GPU) != 0;
                else if (want_cpu)
                    match = (di.type & CL_DEVICE_TYPE_CPU) != 0;
                else if (spec)
                    match = contains_nocase(di.name, spec);
                else
                    match = pass == 1 || (di.type & CL_DEVICE_TYPE_GPU) != 0;
                if (match) {
                    *platform = plats[p];
                    *device = devs[d];
                    *info = di;
                    return GB_OK;
                }
            }
        }
        if (total == 0)
            return gb_errorf(GB_NO_DEVICE, "no OpenCL device found on %u platform(s): %s", (unsigned)np,
                             INSTALL_HINT);
        if (spec)
            break;
    }
    if (by_index)
        return gb_errorf(GB_NO_DEVICE, "device %s does not exist (see `gbgi devices` for the P:D list)", spec);
    if (want_gpu || want_cpu)
        return gb_errorf(GB_NO_DEVICE, "no OpenCL device of type %s (choose one of `gbgi devices` with --device P:D)",
                         spec);
    return gb_errorf(GB_NO_DEVICE, "no OpenCL device matches '%s' (choose one of `gbgi devices` with --device P:D)",
                     spec);
}

gb_status gb_cl_device_rank_spec(const char *spec, unsigned local_rank, char *out, size_t size)
{
    spec = spec_or_env(spec);
    snprintf(out, size, "%s", spec ? spec : "");
    if (spec)
        return GB_OK;
    cl_platform_id plats[MAX_PLATFORMS];
    cl_uint np = 0;
    /* No platform: "" too, and the render reports it (or falls back to the host) as one
     * process does. */
    if (clGetPlatformIDs(MAX_PLATFORMS, plats, &np) != CL_SUCCESS || np == 0)
        return GB_OK;
    if (np > MAX_PLATFORMS)
        np = MAX_PLATFORMS;
    /* The GPUs in `gbgi devices` order, as P:D pairs; then number local_rank mod their count. */
    unsigned gpu_p[MAX_PLATFORMS * MAX_DEVICES], gpu_d[MAX_PLATFORMS * MAX_DEVICES], gpus = 0;
    gb_status st = GB_OK;
    for (cl_uint p = 0; p < np; p++) {
        cl_device_id devs[MAX_DEVICES];
        cl_uint nd = 0;
        if ((st = get_devices(plats[p], devs, &nd)) != GB_OK)
            return st;
        for (cl_uint d = 0; d < nd; d++) {
            cl_device_type type = 0;
            GB_CL_TRY(clGetDeviceInfo(devs[d], CL_DEVICE_TYPE, sizeof type, &type, NULL), st, fail);
            if (type & CL_DEVICE_TYPE_GPU) {
                gpu_p[gpus] = p;
                gpu_d[gpus++] = d;
            }
        }
    }
    /* No GPU: the default device, shared (PoCL has one CPU device). */
    if (gpus)
        snprintf(out, size, "%u:%u", gpu_p[local_rank % gpus], gpu_d[local_rank % gpus]);
    return GB_OK;
fail:
    return st;
}

gb_status gb_cl_context_create(const char *spec, gb_cl_context **out)
{
    gb_status st = GB_OK;
    cl_int err = CL_SUCCESS;
    *out = NULL;
    gb_cl_context *ctx = gb_calloc(1, sizeof *ctx);
    if (!ctx)
        return gb_errorf(GB_NOMEM, "out of host memory creating the OpenCL context");
    if ((st = gb_cl_device_find(spec, &ctx->platform, &ctx->device, &ctx->info)) != GB_OK)
        goto fail;
    if (!ctx->info.has_int64_atomics) {
        st = gb_errorf(GB_MISSING_EXTENSION,
                       "device %u:%u (%s) lacks cl_khr_int64_base_atomics, which the voxel hash needs; "
                       "choose another with --device P:D (see `gbgi devices`)",
                       ctx->info.platform_index, ctx->info.device_index, ctx->info.name);
        goto fail;
    }
    cl_context_properties props[] = {CL_CONTEXT_PLATFORM, (cl_context_properties)ctx->platform, 0};
    GB_CL_TRY_PAR(ctx->context = clCreateContext(props, 1, &ctx->device, NULL, NULL, &err), err, st, fail);
    GB_CL_TRY_PAR(ctx->queue = clCreateCommandQueue(ctx->context, ctx->device, CL_QUEUE_PROFILING_ENABLE, &err),
                  err, st, fail_context);
    gb_cl_profile_init(ctx);
    const char *hp = getenv("GBGI_HUGE_PAGES");
    ctx->huge_pages = (ctx->info.type & CL_DEVICE_TYPE_CPU) && !(hp && strcmp(hp, "0") == 0);
    *out = ctx;
    return GB_OK;
fail_context:
    clReleaseContext(ctx->context);
fail:
    gb_free(ctx);
    return st;
}

void gb_cl_context_destroy(gb_cl_context *ctx)
{
    if (!ctx)
        return;
    if (ctx->queue) {
        clFinish(ctx->queue);
        clReleaseCommandQueue(ctx->queue);
    }
    if (ctx->context)
        clReleaseContext(ctx->context);
    gb_cl_profile_print(ctx);
    gb_free(ctx->profile);
    gb_free(ctx);
}
