/* SPDX-License-Identifier: MIT */
/* The OpenCL runtime layer: device listing and selection, error mapping, buffers (limits, fault
 * injection, accounting), program builds (failure log, cache, disk override), and the `devices`
 * and `bench kernels` commands. */
#include "support/cl_fixture.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bench/bench_kernels.h"
#include "cl/buffer.h"
#include "cl/check.h"
#include "cl/graph_kernels.h"
#include "cl/program.h"
#include "cli/commands.h"
#include "common/pack.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"

/* Reads everything written to f so far into buf (NUL-terminated). */
static void slurp(FILE *f, char *buf, size_t size)
{
    fflush(f);
    rewind(f);
    size_t n = fread(buf, 1, size - 1, f);
    buf[n] = '\0';
}

static void test_device_list_names_every_column(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    FILE *f = tmpfile();
    assert_non_null(f);
    assert_int_equal(gb_cl_device_list(f), GB_OK);
    char buf[8192];
    slurp(f, buf, sizeof buf);
    fclose(f);
    assert_non_null(strstr(buf, "int64 atomics"));
    assert_non_null(strstr(buf, "0:0"));
    assert_non_null(strstr(buf, "OpenCL C"));
    char pd[32];
    snprintf(pd, sizeof pd, "%u:%u", ctx->info.platform_index, ctx->info.device_index);
    assert_non_null(strstr(buf, pd));
}

static void test_device_find_accepts_each_spec_form(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    cl_platform_id p;
    cl_device_id d;
    gb_cl_device_info info;
    char spec[64];
    snprintf(spec, sizeof spec, "%u:%u", ctx->info.platform_index, ctx->info.device_index);
    assert_int_equal(gb_cl_device_find(spec, &p, &d, &info), GB_OK);
    assert_string_equal(info.name, ctx->info.name);
    /* A substring of the name, in another case. */
    snprintf(spec, sizeof spec, "%.6s", ctx->info.name);
    for (char *c = spec; *c; c++)
        *c = (char)(*c >= 'a' && *c <= 'z' ? *c - 32 : *c);
    assert_int_equal(gb_cl_device_find(spec, &p, &d, &info), GB_OK);
    const char *type = gb_cl_device_type_name(ctx->info.type);
    assert_int_equal(gb_cl_device_find(type, &p, &d, &info), GB_OK);
    assert_string_equal(gb_cl_device_type_name(info.type), type);
    gb_status st = gb_cl_device_find("gpu", &p, &d, &info);
    assert_true(st == GB_OK ? (info.type & CL_DEVICE_TYPE_GPU) != 0 : st == GB_NO_DEVICE);
}

static void test_device_find_rejects_unknown_specs(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    (void)ctx;
    cl_platform_id p;
    cl_device_id d;
    gb_cl_device_info info;
    assert_int_equal(gb_cl_device_find("9:9", &p, &d, &info), GB_NO_DEVICE);
    assert_non_null(strstr(gb_log_last_error(), "9:9"));
    assert_int_equal(gb_cl_device_find("no-such-device-xyz", &p, &d, &info), GB_NO_DEVICE);
    assert_non_null(strstr(gb_log_last_error(), "--device"));
    /* GBGI_DEVICE applies when no spec is given. */
    setenv("GBGI_DEVICE", "7:3", 1);
    assert_int_equal(gb_cl_device_find(NULL, &p, &d, &info), GB_NO_DEVICE);
    gb_cl_context *other = NULL;
    assert_int_equal(gb_cl_context_create(NULL, &other), GB_NO_DEVICE);
    assert_null(other);
    unsetenv("GBGI_DEVICE");
    assert_int_equal(gb_cl_device_find(NULL, &p, &d, &info), GB_OK);
}

static gb_status try_call(cl_int err)
{
    gb_status st = GB_OK;
    GB_CL_TRY(err, st, fail);
fail:
    return st;
}

static void test_cl_try_maps_allocation_errors_to_device_oom(void **state)
{
    (void)state;
    assert_int_equal(try_call(CL_SUCCESS), GB_OK);
    assert_int_equal(try_call(CL_OUT_OF_RESOURCES), GB_DEVICE_OOM);
    assert_non_null(strstr(gb_log_last_error(), "CL_OUT_OF_RESOURCES (-5)"));
    assert_non_null(strstr(gb_log_last_error(), "test_cl_device.c:"));
    assert_int_equal(try_call(CL_MEM_OBJECT_ALLOCATION_FAILURE), GB_DEVICE_OOM);
    assert_int_equal(try_call(CL_OUT_OF_HOST_MEMORY), GB_DEVICE_OOM);
    assert_int_equal(try_call(CL_INVALID_VALUE), GB_OPENCL);
    assert_int_equal(try_call(CL_BUILD_PROGRAM_FAILURE), GB_KERNEL_BUILD);
    assert_string_equal(gb_cl_error_name(CL_INVALID_KERNEL_NAME), "CL_INVALID_KERNEL_NAME");
    assert_string_equal(gb_cl_error_name(-9999), "CL_UNKNOWN_ERROR");
}

static void test_buffer_limits_faults_and_accounting(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    cl_mem a = NULL, b = NULL;
    size_t base = ctx->bytes_current;
    /* Above CL_DEVICE_MAX_MEM_ALLOC_SIZE: refused before the driver sees it. */
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)ctx->info.max_alloc_bytes + 1u, NULL, &a),
                     GB_DEVICE_OOM);
    assert_null(a);
    /* The fault hook fails device buffers like host allocations. */
    gb_fault_set(1);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, 64, NULL, &a), GB_DEVICE_OOM);
    assert_null(a);
    assert_non_null(strstr(gb_log_last_error(), "injected"));
    gb_fault_set(0);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, 1000, NULL, &a), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, 3000, NULL, &b), GB_OK);
    assert_int_equal(ctx->bytes_current, base + 4000);
    assert_true(ctx->bytes_peak >= base + 4000);
    gb_cl_buffer_release(ctx, &b);
    assert_null(b);
    assert_int_equal(ctx->bytes_current, base + 1000);
    gb_cl_buffer_release(ctx, &a);
    gb_cl_buffer_release(ctx, &a); /* NULL: nothing */
    assert_int_equal(ctx->bytes_current, base);
}

/* Every allocation of a whole voxel pipeline, failed in turn, gives a clean status (host or
 * device out of memory) and leaks nothing (checked by the asan preset). */
static void test_hash_unique_fault_injection_returns_clean_status(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    uint64_t keys[100];
    for (int i = 0; i < 100; i++)
        keys[i] = gb_voxel_key_pack(i % 37, 0, 0, 0, 0, 0);
    gb_cl_graph *g = NULL;
    assert_int_equal(gb_cl_graph_create(ctx, 64, NULL, &g), GB_OK);
    cl_mem kb = NULL, ids = NULL, dense = NULL;
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof keys, keys, &kb), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, 400, NULL, &ids), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, 800, NULL, &dense), GB_OK);
    size_t base = ctx->bytes_current;
    long before = gb_fault_count();
    gb_cl_hash h = {0};
    uint32_t count = 0;
    /* A 16-slot table forces one retry, so the retry path is covered too. The graph's
     * temporaries are given back after each call, so that every call allocates the same. */
    assert_int_equal(gb_cl_hash_unique(g, kb, 100, 16, &h, ids, dense, &count), GB_OK);
    assert_int_equal(count, 37);
    gb_cl_hash_cleanup(g, &h);
    gb_cl_graph_release_scratch(g);
    long allocs = gb_fault_count() - before;
    assert_true(allocs >= 4);
    for (long k = 1; k <= allocs; k++) {
        gb_fault_set(k);
        gb_status st = gb_cl_hash_unique(g, kb, 100, 16, &h, ids, dense, &count);
        gb_fault_set(0);
        assert_true(st == GB_DEVICE_OOM || st == GB_NOMEM);
        assert_null(h.table);
        gb_cl_graph_release_scratch(g);
        assert_int_equal(ctx->bytes_current, base);
    }
    gb_cl_buffer_release(ctx, &dense);
    gb_cl_buffer_release(ctx, &ids);
    gb_cl_buffer_release(ctx, &kb);
    gb_cl_graph_destroy(g);
}

static char *make_temp_dir(char *buf, size_t size)
{
    snprintf(buf, size, "/tmp/gbgi-test-XXXXXX");
    return mkdtemp(buf);
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_program_build_failure_prints_device_options_and_log(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    char dir[64], sub[128], path[192];
    assert_non_null(make_temp_dir(dir, sizeof dir));
    snprintf(sub, sizeof sub, "%s/graph", dir);
    assert_int_equal(mkdir(sub, 0700), 0);
    snprintf(path, sizeof path, "%s/graph/broken.cl", dir);
    write_text(path, "__kernel void gb_broken(__global uint *o) { o[0] = undeclared_name; }\n");
    setenv("GBGI_KERNEL_DIR", dir, 1);
    FILE *log = tmpfile();
    assert_non_null(log);
    gb_log_set_stream(log);
    cl_program prog = NULL;
    gb_status st = gb_cl_program_build(ctx, "graph/broken.cl", "-DGB_TEST_FEATURE=1", NULL, &prog);
    gb_log_set_stream(NULL);
    unsetenv("GBGI_KERNEL_DIR");
    assert_int_equal(st, GB_KERNEL_BUILD);
    assert_null(prog);
    char buf[16384];
    slurp(log, buf, sizeof buf);
    fclose(log);
    assert_non_null(strstr(buf, ctx->info.name));
    assert_non_null(strstr(buf, "-cl-std=CL1.2"));
    assert_non_null(strstr(buf, "-DGB_TEST_FEATURE=1"));
    assert_non_null(strstr(buf, "undeclared_name")); /* the build log itself */
    remove(path);
    rmdir(sub);
    rmdir(dir);
}

static void test_program_disk_override_and_cache(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    char dir[64], kdir[1024];
    assert_non_null(make_temp_dir(dir, sizeof dir));
    const char *old_xdg = getenv("XDG_CACHE_HOME");
    char *saved = old_xdg ? strdup(old_xdg) : NULL;
    setenv("XDG_CACHE_HOME", dir, 1);
    /* On PoCL the default is PoCL's own cache: no gbgi binary. */
    unsetenv("GBGI_CL_BINARY_CACHE");
    if (strstr(ctx->info.platform, "Portable Computing Language")) {
        cl_program p0 = NULL;
        int h0 = -1;
        for (int rep = 0; rep < 2; rep++) {
            assert_int_equal(gb_cl_program_build(ctx, "graph/segmented_sum.cl", "-DGB_CACHE_TEST=0", &h0, &p0), GB_OK);
            assert_int_equal(h0, 0);
            clReleaseProgram(p0);
        }
    }
    setenv("GBGI_CL_BINARY_CACHE", "1", 1); /* the binary cache itself, on every platform */
    /* From disk: graph/hash.cl includes common/hash.h through -I <dir>. */
    snprintf(kdir, sizeof kdir, "%s/kernels", GB_SOURCE_DIR);
    setenv("GBGI_KERNEL_DIR", kdir, 1);
    cl_program prog = NULL;
    int hit = -1;
    assert_int_equal(gb_cl_program_build(ctx, "graph/hash.cl", NULL, &hit, &prog), GB_OK);
    clReleaseProgram(prog);
    unsetenv("GBGI_KERNEL_DIR");
    /* Embedded, cold then warm: the second build loads the cached binary. */
    assert_int_equal(gb_cl_program_build(ctx, "graph/segmented_sum.cl", "-DGB_CACHE_TEST=1", &hit, &prog), GB_OK);
    assert_int_equal(hit, 0);
    clReleaseProgram(prog);
    assert_int_equal(gb_cl_program_build(ctx, "graph/segmented_sum.cl", "-DGB_CACHE_TEST=1", &hit, &prog), GB_OK);
    assert_int_equal(hit, 1);
    cl_kernel k = NULL;
    assert_int_equal(gb_cl_kernel_create(prog, "gb_segmented_sum", &k), GB_OK);
    clReleaseKernel(k);
    assert_int_equal(gb_cl_kernel_create(prog, "gb_no_such_kernel", &k), GB_OPENCL);
    clReleaseProgram(prog);
    /* Other options are another cache entry. */
    assert_int_equal(gb_cl_program_build(ctx, "graph/segmented_sum.cl", "-DGB_CACHE_TEST=2", &hit, &prog), GB_OK);
    assert_int_equal(hit, 0);
    clReleaseProgram(prog);
    unsetenv("GBGI_CL_BINARY_CACHE");
    if (saved) {
        setenv("XDG_CACHE_HOME", saved, 1);
        free(saved);
    } else {
        unsetenv("XDG_CACHE_HOME");
    }
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
    assert_null(gb_cl_program_embedded_source("graph/none.cl"));
}

static void test_cmd_devices_and_bench_kernels_run(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    char *dev_argv[] = {"devices", NULL};
    assert_int_equal(gb_cmd_devices(1, dev_argv), GB_OK);
    char *bad_argv[] = {"devices", "--frobnicate", NULL};
    assert_int_equal(gb_cmd_devices(2, bad_argv), GB_USAGE);
    char *bench_bad[] = {"kernels", "--n", "12x", NULL};
    assert_int_equal(gb_cmd_bench_kernels(3, bench_bad), GB_USAGE);
    if (gb_cl_fixture_simulated(ctx)) {
        print_message("bench run skipped on Oclgrind: its copy bound moves 2 x 128 MiB (8M work-items, hours "
                      "there); the graph kernels it times are checked by test_cl_hash and test_cl_scan\n");
        return;
    }
    /* A tiny run: checks the JSON's schema, never the figures (timings are not pass/fail). */
    char json[64];
    snprintf(json, sizeof json, "/tmp/gbgi-bench-%ld.json", (long)getpid());
    char *bench_argv[] = {"kernels", "--n", "4096", "--reps", "1", "--json", json, NULL};
    assert_int_equal(gb_cmd_bench_kernels(7, bench_argv), GB_OK);
    char *text = NULL;
    size_t size = 0;
    assert_int_equal(gb_file_read_all(json, &text, &size), GB_OK);
    const char *names[] = {"\"voxel_insert\"", "\"voxel_lookup\"", "\"scan\"", "\"compact\"", "\"voxel_ids\"",
                           "\"edge_insert\"", "\"csr_build\"", "\"segmented_sum\"", "\"transfer_sweep\"",
                           "\"copy_gbytes_per_s\"", "\"ratio_to_copy\"", "\"host_reference_items_per_s\"",
                           "\"platform\""};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        assert_non_null(strstr(text, names[i]));
    gb_free(text);
    remove(json);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_device_list_names_every_column),
        cmocka_unit_test(test_device_find_accepts_each_spec_form),
        cmocka_unit_test(test_device_find_rejects_unknown_specs),
        cmocka_unit_test(test_cl_try_maps_allocation_errors_to_device_oom),
        cmocka_unit_test(test_buffer_limits_faults_and_accounting),
        cmocka_unit_test(test_hash_unique_fault_injection_returns_clean_status),
        cmocka_unit_test(test_program_build_failure_prints_device_options_and_log),
        cmocka_unit_test(test_program_disk_override_and_cache),
        cmocka_unit_test(test_cmd_devices_and_bench_kernels_run),
    };
    return cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
}
