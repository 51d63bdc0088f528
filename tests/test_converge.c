/* SPDX-License-Identifier: MIT */
/* gbgi bench converge as a user runs it, on a tiny scene at tiny budgets: the reference is made
 * and its noise stored, the benchmark writes its JSON and CSV keys, a too noisy reference is
 * refused, usage errors exit 2. The graph stages run on the host (--graph-host) so that the test
 * needs no OpenCL device. No timing assertions. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/file.h"
#include "image/exr.h"
#include "support/cli_run.h"

#define slurp gb_test_slurp
#define exists gb_test_exists


static const char *source_dir(void)
{
    const char *s = getenv("GBGI_SOURCE_DIR");
    return s && *s ? s : GB_SOURCE_DIR;
}

/* Runs "gbgi bench converge ARGS" in the test folder, output to OUT; returns the exit code. */
static int run(const char *args, const char *out)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "bench converge %s", args);
    return gb_test_run(cmd, out);
}





static void test_converge_usage_errors(void **state)
{
    (void)state;
    assert_int_equal(run("--help", NULL), 0);
    assert_int_equal(run("", NULL), 2);
    char args[1024];
    snprintf(args, sizeof args, "%s/scenes/suite/bleeding.gltf", source_dir());
    assert_int_equal(run(args, "u.txt"), 2); /* no --reference */
    char *u = slurp("u.txt");
    assert_non_null(u);
    assert_non_null(strstr(u, "--reference"));
    free(u);
    snprintf(args, sizeof args, "%s/scenes/suite/bleeding.gltf --reference r.exr --budgets 4,2", source_dir());
    assert_int_equal(run(args, NULL), 2);
    assert_int_equal(run("--suite x.gltf", NULL), 2);
}

static void test_converge_reference_json_csv(void **state)
{
    (void)state;
    char args[2048];
    const char *scene_fmt = "%s/scenes/suite/bleeding.gltf --width 12 --height 12 --threads 2 --quiet ";
    char scene[1024];
    snprintf(scene, sizeof scene, scene_fmt, source_dir());
    snprintf(args, sizeof args, "%s --make-reference ref.exr --ref-spp 256 --ref-parts 2", scene);
    assert_int_equal(run(args, "ref.txt"), 0);
    assert_true(exists("ref.exr"));
    assert_false(exists("ref.exr.part0.exr")); /* parts are removed once averaged */
    char path[512];
    snprintf(path, sizeof path, "%s/ref.exr", gb_test_dir);
    gb_exr_attr_value v;
    assert_int_equal(gb_exr_read_attr(path, "gbgi:ref_noise_relmse", &v), GB_OK);
    assert_int_equal(v.type, GB_ATTR_FLOAT);
    assert_true(v.f > 0.0f);
    assert_int_equal(gb_exr_read_attr(path, "gbgi:spp", &v), GB_OK);
    assert_int_equal(v.i, 256);

    snprintf(args, sizeof args, "%s --reference ref.exr --budgets 1,2 --seeds 2 --graph-host --json b.json --csv b.csv",
             scene);
    assert_int_equal(run(args, "b.txt"), 0);
    char *j = slurp("b.json");
    assert_non_null(j);
    static const char *const keys[] = {
        "\"scene\": \"bleeding\"", "\"width\": 12", "\"height\": 12", "\"seeds\": 2", "\"budgets\": [1, 2]",
        "\"reference_noise_relmse\"", "\"build_seconds_cold\"", "\"build_seconds_warm\"", "\"setup_seconds\"",
        "\"gbgi_options\"", "\"voxel_px\"", "\"gather\"", "\"runs\"", "\"pt\"", "\"gbgi\"", "\"seconds\"",
        "\"relmse\"", "\"cpu_seconds\"", "\"ratio_cpu\"", "\"relmse_std\"", "\"rmse\"", "\"rmse_std\"",
        "\"bias2\"", "\"variance\"", "\"bias_share\"",
        "\"targets\"", "\"pt_spp\": 16", "\"pt_spp\": 64", "\"pt_spp\": 256", "\"ratio\"", "\"status\"",
        "\"equal_time\""};
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++)
        if (!strstr(j, keys[i]))
            fail_msg("JSON lacks %s: %s", keys[i], j);
    free(j);
    char *c = slurp("b.csv");
    assert_non_null(c);
    assert_non_null(strstr(c, "scene,method,spp,seed,seconds,render_seconds,build_seconds,relmse,rmse,cpu_seconds\n"));
    assert_non_null(strstr(c, "bleeding,pt,1,0,"));
    assert_non_null(strstr(c, "bleeding,pt,2,1,"));
    assert_non_null(strstr(c, "bleeding,gbgi,2,1,"));
    assert_non_null(strstr(c, "bleeding,reference_noise,"));
    free(c);
    char *t = slurp("b.txt");
    assert_non_null(t);
    assert_non_null(strstr(t, "target = pt @  64 spp"));
    free(t);
}

/* A 4-spp reference in two parts against pt at 64 and 128 spp must be refused. The scene is the
 * large dim light: its noise is well behaved, so two parts estimate it (~0.06 in relMSE, pt's
 * error against it ~0.08: refused by a factor 3 or more over eight part seeds). A scene with rare
 * bright events (a small light seen from the camera, caustic paths) is no good here: two 2-spp
 * parts that both miss an event estimate zero noise for it, and pt's error against such a
 * reference is then ~10× the estimate, so the benchmark rightly cannot tell. */
static void test_converge_refuses_noisy_reference(void **state)
{
    (void)state;
    char args[2048];
    snprintf(args, sizeof args,
             "%s/scenes/suite/large_dim_light.gltf --width 16 --height 16 --quiet --make-reference noisy.exr "
             "--ref-spp 4 --ref-parts 2",
             source_dir());
    assert_int_equal(run(args, NULL), 0);
    snprintf(args, sizeof args,
             "%s/scenes/suite/large_dim_light.gltf --width 16 --height 16 --quiet --reference noisy.exr "
             "--budgets 64,128 --seeds 1 --graph-host --json n.json",
             source_dir());
    assert_int_equal(run(args, "n.txt"), 1);
    char *n = slurp("n.txt");
    assert_non_null(n);
    if (!strstr(n, "too noisy"))
        fail_msg("no refusal message: %s", n);
    free(n);
    assert_false(exists("n.json"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_converge_usage_errors),
        cmocka_unit_test(test_converge_reference_json_csv),
        cmocka_unit_test(test_converge_refuses_noisy_reference),
    };
    return cmocka_run_group_tests(tests, gb_test_dir_setup, gb_test_dir_teardown);
}
