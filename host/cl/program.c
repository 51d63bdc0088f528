/* SPDX-License-Identifier: MIT */
#include "cl/program.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cl/check.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
#include "kernel_sources.h"

const char *gb_cl_program_embedded_source(const char *name)
{
    for (unsigned i = 0; i < gb_kernel_source_count; i++)
        if (strcmp(gb_kernel_sources[i].name, name) == 0)
            return gb_kernel_sources[i].source;
    return NULL;
}

/* FNV-1a, 64 bits: a cache key, not a security measure (a collision only loads a wrong binary
 * if two different inputs collide, which at 64 bits is negligible for a user's cache). */
static uint64_t fnv1a(uint64_t h, const char *s)
{
    for (; *s; s++) {
        h ^= (unsigned char)*s;
        h *= 0x100000001b3ULL;
    }
    h ^= 0xff; /* separator, so that ("ab","c") and ("a","bc") differ */
    return h * 0x100000001b3ULL;
}

static int make_dir(const char *path)
{
    return mkdir(path, 0755) == 0 || errno == EEXIST;
}

/* Whether ctx's platform is PoCL, which keeps its own cache of every build and of every kernel's
 * compiled work-group function ($POCL_CACHE_DIR, else $XDG_CACHE_HOME/pocl/kcache). */
static int platform_is_pocl(const gb_cl_context *ctx)
{
    return strstr(ctx->info.platform, "Portable Computing Language") != NULL;
}

/* Writes "<cache>/<name with / as _>-<hash>.bin" into path, creating the folders; 0 if none. */
static int cache_path(const gb_cl_context *ctx, const char *name, uint64_t key, char *path, size_t size)
{
    const char *no = getenv("GBGI_NO_CACHE");
    const char *bin = getenv("GBGI_CL_BINARY_CACHE");
    if (no && strcmp(no, "1") == 0)
        return 0;
    /* Off on PoCL unless GBGI_CL_BINARY_CACHE=1: asking PoCL for a program's binary compiles
     * every kernel of it for a generic work-group size, although a render launches about half
     * of them and PoCL compiles each launched one again for its local size (a cold start of the
     * default render spent 7.2 s in the build and 4 s in first launches, with the binary
     * fetched). PoCL's own cache then serves a warm start: the program from its source hash
     * (clang's preprocessor only, ~0.05 s) and each kernel's compiled function.
     * GBGI_CL_BINARY_CACHE=0 turns the cache off everywhere. */
    if (bin && strcmp(bin, "0") == 0)
        return 0;
    if (platform_is_pocl(ctx) && !(bin && strcmp(bin, "1") == 0))
        return 0;
    char dir[1024];
    const char *xdg = getenv("XDG_CACHE_HOME");
    const char *home = getenv("HOME");
    if (xdg && *xdg) {
        snprintf(dir, sizeof dir, "%s", xdg);
    } else if (home && *home) {
        snprintf(dir, sizeof dir, "%s/.cache", home);
    } else {
        return 0;
    }
    if (!make_dir(dir))
        return 0;
    size_t n = strlen(dir);
    if (n + 6 >= sizeof dir)
        return 0;
    memcpy(dir + n, "/gbgi", 6);
    if (!make_dir(dir))
        return 0;
    char flat[256];
    snprintf(flat, sizeof flat, "%s", name);
    for (char *c = flat; *c; c++)
        if (*c == '/' || *c == '.')
            *c = '_';
    int w = snprintf(path, size, "%s/%s-%016llx.bin", dir, flat, (unsigned long long)key);
    return w > 0 && (size_t)w < size;
}

static void print_log(gb_cl_context *ctx, cl_program prog, gb_log_level level)
{
    size_t size = 0;
    if (clGetProgramBuildInfo(prog, ctx->device, CL_PROGRAM_BUILD_LOG, 0, NULL, &size) != CL_SUCCESS || size < 2)
        return;
    char *log = gb_malloc(size + 1);
    if (!log)
        return;
    if (clGetProgramBuildInfo(prog, ctx->device, CL_PROGRAM_BUILD_LOG, size, log, NULL) == CL_SUCCESS) {
        log[size] = '\0';
        /* One log line per message, so that nothing is cut at the logger's line length. */
        for (char *line = log; line && *line;) {
            char *nl = strchr(line, '\n');
            if (nl)
                *nl = '\0';
            if (*line)
                gb_logf(level, "  %s", line);
            line = nl ? nl + 1 : NULL;
        }
    }
    gb_free(log);
}

static int try_cached(gb_cl_context *ctx, const char *path, const char *opts, cl_program *out)
{
    char *data = NULL;
    size_t size = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    fclose(f);
    if (gb_file_read_all(path, &data, &size) != GB_OK || size == 0) {
        gb_free(data);
        return 0;
    }
    cl_int err = CL_SUCCESS, bin_status = CL_SUCCESS;
    const unsigned char *bin = (const unsigned char *)data;
    cl_program prog = clCreateProgramWithBinary(ctx->context, 1, &ctx->device, &size, &bin, &bin_status, &err);
    gb_free(data);
    if (err != CL_SUCCESS || bin_status != CL_SUCCESS) {
        if (prog)
            clReleaseProgram(prog);
        gb_debugf("program cache: %s is not usable (%s), rebuilding", path, gb_cl_error_name(err));
        return 0;
    }
    if (clBuildProgram(prog, 1, &ctx->device, opts, NULL, NULL) != CL_SUCCESS) {
        clReleaseProgram(prog);
        gb_debugf("program cache: %s did not build, rebuilding", path);
        return 0;
    }
    *out = prog;
    return 1;
}

static void save_cached(cl_program prog, const char *path)
{
    size_t size = 0;
    unsigned char *bin = NULL;
    char tmp[1100];
    FILE *f = NULL;
    if (clGetProgramInfo(prog, CL_PROGRAM_BINARY_SIZES, sizeof size, &size, NULL) != CL_SUCCESS || size == 0)
        return;
    if (!(bin = gb_malloc(size)))
        return;
    unsigned char *bins[1] = {bin};
    if (clGetProgramInfo(prog, CL_PROGRAM_BINARIES, sizeof bins, bins, NULL) != CL_SUCCESS)
        goto done;
    if (gb_file_tmp_path(path, tmp, sizeof tmp) != GB_OK)
        goto done;
    if (!(f = fopen(tmp, "wb")))
        goto done;
    int ok = fwrite(bin, 1, size, f) == size;
    ok = (fclose(f) == 0) && ok;
    if (!ok) {
        gb_file_abort(tmp);
        goto done;
    }
    if (gb_file_commit(tmp, path) != GB_OK)
        gb_debugf("program cache: cannot write %s", path);
done:
    gb_free(bin);
}

gb_status gb_cl_program_build(gb_cl_context *ctx, const char *name, const char *options, int *from_cache,
                              cl_program *out)
{
    gb_status st = GB_OK;
    cl_int err = CL_SUCCESS;
    char *disk = NULL, *opts = NULL;
    cl_program prog = NULL;
    const char *src = NULL;
    *out = NULL;
    if (from_cache)
        *from_cache = 0;

    const char *dir = getenv("GBGI_KERNEL_DIR");
    const char *werror_env = getenv("GBGI_CL_WERROR");
    int werror = werror_env && strcmp(werror_env, "1") == 0;
    if (dir && *dir) {
        char path[1024];
        size_t size = 0;
        snprintf(path, sizeof path, "%s/%s", dir, name);
        if ((st = gb_file_read_all(path, &disk, &size)) != GB_OK)
            goto done;
        src = disk;
    } else {
        src = gb_cl_program_embedded_source(name);
        if (!src) {
            st = gb_errorf(GB_KERNEL_BUILD, "no embedded kernel source named %s", name);
            goto done;
        }
    }
    size_t opts_size = 64 + (options ? strlen(options) : 0) + (dir ? strlen(dir) : 0);
    if (!(opts = gb_malloc(opts_size))) {
        st = gb_errorf(GB_NOMEM, "out of host memory building %s", name);
        goto done;
    }
    snprintf(opts, opts_size, "-cl-std=CL1.2%s%s%s%s%s", werror ? " -Werror" : "", dir && *dir ? " -I " : "",
             dir && *dir ? dir : "", options && *options ? " " : "", options ? options : "");

    uint64_t key = 0xcbf29ce484222325ULL;
    key = fnv1a(key, src);
    key = fnv1a(key, opts);
    key = fnv1a(key, ctx->info.name);
    key = fnv1a(key, ctx->info.driver_version);
    key = fnv1a(key, ctx->info.device_version);
    key = fnv1a(key, ctx->info.platform);
    char path[1200];
    int cacheable = cache_path(ctx, name, key, path, sizeof path);
    if (cacheable && try_cached(ctx, path, opts, &prog)) {
        if (from_cache)
            *from_cache = 1;
        *out = prog;
        goto done;
    }

    GB_CL_TRY_PAR(prog = clCreateProgramWithSource(ctx->context, 1, &src, NULL, &err), err, st, done);
    err = clBuildProgram(prog, 1, &ctx->device, opts, NULL, NULL);
    if (err != CL_SUCCESS) {
        gb_logf(GB_LOG_ERROR, "building %s for %s (%s) with options \"%s\" failed (%s); build log:", name,
                ctx->info.name, ctx->info.platform, opts, gb_cl_error_name(err));
        print_log(ctx, prog, GB_LOG_ERROR);
        st = gb_errorf(GB_KERNEL_BUILD, "kernel build failed: %s on %s, options \"%s\"", name, ctx->info.name, opts);
        clReleaseProgram(prog);
        prog = NULL;
        goto done;
    }
    if (gb_log_get_level() >= GB_LOG_DEBUG)
        print_log(ctx, prog, GB_LOG_DEBUG);
    if (cacheable)
        save_cached(prog, path);
    *out = prog;
done:
    gb_free(opts);
    gb_free(disk);
    return st;
}

gb_status gb_cl_kernel_create(cl_program program, const char *name, cl_kernel *out)
{
    cl_int err = CL_SUCCESS;
    *out = clCreateKernel(program, name, &err);
    if (err != CL_SUCCESS) {
        *out = NULL;
        return gb_errorf(gb_cl_status_from_error(err), "clCreateKernel(%s) -> %s (%d)", name,
                         gb_cl_error_name(err), (int)err);
    }
    return GB_OK;
}
