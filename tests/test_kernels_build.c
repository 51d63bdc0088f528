/* SPDX-License-Identifier: MIT */
/* Every embedded kernel source (kernels/<dir>/<name>.cl) builds with -cl-std=CL1.2 -Werror
 * (STYLE B7), from source: the gbgi program cache is off here so that a cached binary cannot
 * hide a source that no longer builds. On the fixture's device, on every other OpenCL device of
 * the machine, and, on PoCL's CPU device, for every CPU target PoCL can build for here (its
 * kernel-library variants, chosen with POCL_KERNELLIB_NAME, from SSE2 to AVX-512): a construct
 * whose meaning or calling convention depends on the vector ISA (a wide vector crossing a call)
 * fails on one of them. */
#include "support/cl_fixture.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cl/program.h"
#include "kernel_sources.h"

/* PoCL 3.1's x86-64 kernel-library variants (share/pocl/kernel-x86_64-*-VARIANT.bc). A variant
 * the host CPU cannot run falls back to the host's own, which then shows as a repeated device
 * name. */
static const char *const pocl_variants[] = {"sse2",     "ssse3",    "sse41", "avx",
                                            "avx_f16c", "avx_fma4", "avx2",  "avx512"};
#define NUM_VARIANTS (sizeof pocl_variants / sizeof pocl_variants[0])
#define CHILD_ENV "GB_TEST_KERNELS_BUILD_CHILD"

/* Builds every embedded source on ctx's device; returns how many failed. */
static unsigned build_all(gb_cl_context *ctx)
{
    unsigned failed = 0;
    setenv("GBGI_NO_CACHE", "1", 1);
    setenv("GBGI_CL_WERROR", "1", 1);
    for (unsigned i = 0; i < gb_kernel_source_count; i++) {
        cl_program prog = NULL;
        const char *name = gb_kernel_sources[i].name;
        /* Each source starts with its own #line marker, so build logs name the real file. */
        assert_non_null(strstr(gb_kernel_sources[i].source, "#line 1 \""));
        if (gb_cl_program_build(ctx, name, NULL, NULL, &prog) != GB_OK) {
            print_error("kernel source %s does not build on %s (log above)\n", name, ctx->info.name);
            failed++;
            continue;
        }
        cl_uint nk = 0;
        assert_int_equal(clCreateKernelsInProgram(prog, 0, NULL, &nk), CL_SUCCESS);
        assert_true(nk > 0);
        clReleaseProgram(prog);
    }
    unsetenv("GBGI_NO_CACHE");
    return failed;
}

static void test_kernels_build_every_embedded_source(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    assert_true(gb_kernel_source_count > 0);
    /* The child of the PoCL-target test reports which device PoCL made of its variant. */
    print_message("device: %s\n", ctx->info.name);
    assert_int_equal(build_all(ctx), 0);
}

static void test_kernels_build_on_every_device(void **state)
{
    gb_cl_context *fixture;
    GB_CL_FIXTURE(state, fixture);
    cl_platform_id platforms[16];
    cl_uint np = 0;
    assert_int_equal(clGetPlatformIDs(16, platforms, &np), CL_SUCCESS);
    unsigned built = 0, failed = 0;
    for (cl_uint p = 0; p < np && p < 16; p++) {
        cl_uint nd = 0;
        if (clGetDeviceIDs(platforms[p], CL_DEVICE_TYPE_ALL, 0, NULL, &nd) != CL_SUCCESS)
            continue;
        for (cl_uint d = 0; d < nd; d++) {
            if (p == fixture->info.platform_index && d == fixture->info.device_index)
                continue; /* built by the test above */
            char spec[32];
            snprintf(spec, sizeof spec, "%u:%u", (unsigned)p, (unsigned)d);
            gb_cl_context *ctx = NULL;
            if (gb_cl_context_create(spec, &ctx) != GB_OK) {
                /* A device gbgi refuses (no 64-bit atomics) is named by the error above. */
                print_message("device %s: not usable by gbgi, skipped\n", spec);
                continue;
            }
            unsigned f = build_all(ctx);
            print_message("device %s (%s): %s\n", spec, ctx->info.name, f ? "FAILED" : "every source built");
            failed += f;
            built++;
            gb_cl_context_destroy(ctx);
        }
    }
    print_message("%u other device(s) built\n", built);
    assert_int_equal(failed, 0);
}

static void test_kernels_build_every_pocl_cpu_target(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    if (strstr(ctx->info.platform, "Portable Computing Language") == NULL || !(ctx->info.type & CL_DEVICE_TYPE_CPU)) {
        print_message("skipped: the device is not PoCL's CPU device\n");
        skip();
    }
    char self[1024];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    assert_true(len > 0);
    self[len] = '\0';
    char names[NUM_VARIANTS][256];
    unsigned distinct = 0, failed = 0;
    for (unsigned v = 0; v < NUM_VARIANTS; v++) {
        char cmd[1200], line[512];
        names[v][0] = '\0';
        /* A new process: PoCL reads POCL_KERNELLIB_NAME once, when its platform starts. */
        snprintf(cmd, sizeof cmd, "%s=1 POCL_KERNELLIB_NAME=%s '%s' 2>&1", CHILD_ENV, pocl_variants[v], self);
        FILE *out = popen(cmd, "r");
        assert_non_null(out);
        while (fgets(line, sizeof line, out)) {
            const char *dev = strstr(line, "device: ");
            if (dev && names[v][0] == '\0') {
                snprintf(names[v], sizeof names[v], "%s", dev + 8);
                names[v][strcspn(names[v], "\r\n")] = '\0';
            }
            if (strstr(line, "error") || strstr(line, "FAILED"))
                fputs(line, stderr);
        }
        int rc = pclose(out);
        unsigned seen = 0;
        for (unsigned u = 0; u < v; u++)
            seen += strcmp(names[u], names[v]) == 0;
        print_message("variant %-8s -> %-40s %s\n", pocl_variants[v], names[v][0] ? names[v] : "(no device)",
                      rc != 0 ? "FAILED" : seen ? "(same target as above)" : "every source built");
        if (rc != 0 || names[v][0] == '\0')
            failed++;
        else if (!seen)
            distinct++;
    }
    print_message("%u distinct PoCL CPU target(s) built\n", distinct);
    assert_int_equal(failed, 0);
    assert_true(distinct >= 1);
}

int main(void)
{
    if (getenv(CHILD_ENV)) {
        const struct CMUnitTest child[] = {
            cmocka_unit_test(test_kernels_build_every_embedded_source),
        };
        return cmocka_run_group_tests(child, gb_cl_fixture_setup, gb_cl_fixture_teardown);
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_kernels_build_every_embedded_source),
        cmocka_unit_test(test_kernels_build_on_every_device),
        cmocka_unit_test(test_kernels_build_every_pocl_cpu_target),
    };
    return cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
}
