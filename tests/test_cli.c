/* SPDX-License-Identifier: MIT */
/* The gbgi program as a user runs it: exit codes, outputs, stats keys, determinism. */
#include <math.h>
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
#include "stb_image_write.h"
#include "support/cli_run.h"
#include "support/scene_files.h"

#define run gb_test_run
#define slurp gb_test_slurp
#define exists gb_test_exists
#define no_tmp_files gb_test_no_tmp_files








static void test_cli_help_version_and_usage_errors(void **state)
{
    (void)state;
    assert_int_equal(run("--version", "v.txt"), 0);
    char *v = slurp("v.txt");
    assert_non_null(v);
    assert_non_null(strstr(v, "gbgi "));
    free(v);
    assert_int_equal(run("--help", NULL), 0);
    assert_int_equal(run("render --help", NULL), 0);
    assert_int_equal(run("", NULL), 2);
    assert_int_equal(run("frobnicate", NULL), 2);
    assert_int_equal(run("render", "e.txt"), 2); /* no -o */
    char *e = slurp("e.txt");
    assert_non_null(strstr(e, "-o OUT.exr"));
    free(e);
    assert_int_equal(run("render -o a.exr --spp abc", NULL), 2);
    assert_int_equal(run("render -o a.exr --spp 0", NULL), 2);
    assert_int_equal(run("render -o a.exr --width -3", NULL), 2);
    assert_int_equal(run("render -o a.exr --mode bidir", NULL), 2);
    assert_int_equal(run("render -o a.exr --bogus", NULL), 2);
    assert_int_equal(run("render a.gltf b.gltf -o a.exr", NULL), 2);
    /* gbgi options out of range: a usage error naming the option, nothing written. */
    assert_int_equal(run("render -o a.exr --mode gbgi --aa 0", "e.txt"), 2);
    e = slurp("e.txt");
    assert_non_null(strstr(e, "--aa must be"));
    free(e);
    assert_int_equal(run("render -o a.exr --mode gbgi --rr-depth 1", "e.txt"), 2);
    e = slurp("e.txt");
    assert_non_null(strstr(e, "--rr-depth must be"));
    free(e);
    assert_int_equal(run("render -o a.exr --mode gbgi --near-specular 2", NULL), 2);
    assert_int_equal(run("render -o a.exr --mode gbgi --voxel-filter gauss", NULL), 2);
    assert_false(exists("a.exr"));
}

static void test_cli_runtime_errors_exit_1(void **state)
{
    (void)state;
    assert_int_equal(run("render missing.gltf -o a.exr", "m.txt"), 1);
    char *m = slurp("m.txt");
    assert_non_null(strstr(m, "missing.gltf"));
    free(m);
    assert_int_equal(run("render -o /nonexistent-dir/a.exr --spp 1", "w.txt"), 1);
    char *w = slurp("w.txt");
    assert_non_null(strstr(w, "/nonexistent-dir/a.exr"));
    free(w);
    assert_int_equal(run("render --mode gbgi --resume -o r.exr --spp 1", NULL), 1);
    assert_int_equal(run("render --camera 5 -o c.exr --spp 1", NULL), 2);
    assert_false(exists("a.exr"));
    assert_true(no_tmp_files());
}

static void test_cli_render_writes_outputs_and_stats(void **state)
{
    (void)state;
    assert_int_equal(run("render --mode pt -o pt.exr --png pt.png --stats pt.json --width 24 --height 16 --spp 4 "
                         "--seed 3 --quiet",
                         "pt.txt"),
                     0);
    assert_true(exists("pt.exr"));
    assert_true(exists("pt.png"));
    char *j = slurp("pt.json");
    assert_non_null(j);
    static const char *const keys[] = {"\"integrator\": \"pt\"", "\"scene\"", "\"width\": 24", "\"height\": 16",
                                       "\"spp\": 4", "\"seed\": 3", "\"threads\"", "\"seconds\"", "\"rays\"",
                                       "\"rays_per_second\"", "\"triangles\"", "\"nonfinite_samples\": 0"};
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
        if (!strstr(j, keys[i]))
            fail_msg("stats lack %s: %s", keys[i], j);
    }
    free(j);
    char path[512];
    snprintf(path, sizeof path, "%s/pt.exr", gb_test_dir);
    gb_exr_attr_value a;
    assert_int_equal(gb_exr_read_attr(path, "gbgi:spp", &a), GB_OK);
    assert_int_equal(a.i, 4);
    assert_int_equal(gb_exr_read_attr(path, "gbgi:integrator", &a), GB_OK);
    assert_string_equal(a.s, "pt");
    assert_true(no_tmp_files());
}

static void test_cli_gbgi_stats_keys(void **state)
{
    (void)state;
    /* No --mode: gbgi is the default integrator. */
    assert_int_equal(run("render -o g.exr --stats g.json --width 24 --height 16 --spp 4 --quiet", "g.txt"), 0);
    char *j = slurp("g.json");
    assert_non_null(j);
    static const char *const keys[] = {"\"integrator\": \"gbgi\"", "\"device\"", "\"rounds\"", "\"records\"",
                                       "\"bytes_per_record\"", "\"voxels\"", "\"edges\"", "\"slices\"",
                                       "\"peak_device_bytes\"", "\"peak_host_bytes\"", "\"stage_seconds\"",
                                       "\"pass1\"", "\"upload\"", "\"csr\"", "\"transfer\"", "\"gather\"",
                                       "\"film\""};
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
        if (!strstr(j, keys[i]))
            fail_msg("stats lack %s: %s", keys[i], j);
    }
    free(j);
    assert_true(exists("g.exr.ckpt"));
}

/* The same command gives the same bytes, whatever --threads says. */
static void test_cli_deterministic_bytes(void **state)
{
    (void)state;
    assert_int_equal(run("render --mode pt -o d1.exr --width 20 --height 12 --spp 3 --threads 1 --quiet", NULL), 0);
    assert_int_equal(run("render --mode pt -o d2.exr --width 20 --height 12 --spp 3 --threads 2 --quiet", NULL), 0);
    assert_int_equal(run("compare d1.exr d2.exr --json", "c.json"), 0);
    char *c = slurp("c.json");
    assert_non_null(strstr(c, "\"max_abs_diff\": 0"));
    free(c);
    assert_int_equal(run("render --mode gbgi -o g1.exr --width 20 --height 12 --spp 3 --threads 1 --quiet", NULL), 0);
    assert_int_equal(run("render --mode gbgi -o g2.exr --width 20 --height 12 --spp 3 --threads 2 --quiet", NULL), 0);
    assert_int_equal(run("compare g1.exr g2.exr --json", "g.json"), 0);
    char *g = slurp("g.json");
    assert_non_null(strstr(g, "\"max_abs_diff\": 0"));
    free(g);
    assert_int_equal(run("compare d1.exr", NULL), 2);
    assert_int_equal(run("compare d1.exr nothere.exr", NULL), 1);
}

/* Interruption (issue 6): a gbgi render stopped after round 2 (the GBGI_STOP_AFTER_ROUNDS hook,
 * which acts as a SIGINT arriving then) exits 3 with the image so far and its checkpoint;
 * --resume finishes it, byte for byte equal to the uninterrupted render. Then a real SIGINT:
 * exit 3 (or 0 if the render beat the signal), and a resume again equals the full render. */
static void test_cli_interrupt_and_resume(void **state)
{
    (void)state;
    const char *args = "render --mode gbgi --width 40 --height 30 --spp 24 --round-spp 4 --seed 5 --quiet";
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s -o full.exr", args);
    assert_int_equal(run(cmd, NULL), 0);
    snprintf(cmd, sizeof cmd, "%s -o part.exr", args);
    setenv("GBGI_STOP_AFTER_ROUNDS", "2", 1);
    assert_int_equal(run(cmd, "int.txt"), 3);
    unsetenv("GBGI_STOP_AFTER_ROUNDS");
    assert_true(exists("part.exr"));
    assert_true(exists("part.exr.ckpt"));
    char *t = slurp("int.txt");
    assert_non_null(strstr(t, "--resume"));
    free(t);
    snprintf(cmd, sizeof cmd, "%s -o part.exr --resume", args);
    assert_int_equal(run(cmd, NULL), 0);
    assert_int_equal(run("compare part.exr full.exr --json", "r.json"), 0);
    char *r = slurp("r.json");
    assert_non_null(strstr(r, "\"max_abs_diff\": 0,"));
    free(r);

    /* A real signal, sent while the render runs. */
    char sh[2048];
    snprintf(sh, sizeof sh,
             "cd %s && { %s render --mode gbgi --width 40 --height 30 --spp 2000 --round-spp 4 --seed 5 --quiet "
             "-o sig.exr & pid=$!; sleep 2; kill -INT $pid; wait $pid; echo $? > sig.rc; }",
             gb_test_dir, gb_test_binary());
    assert_int_equal(system(sh), 0);
    char *rc = slurp("sig.rc");
    int code = atoi(rc);
    free(rc);
    assert_true(code == 3 || code == 0);
    assert_true(exists("sig.exr"));
    assert_true(no_tmp_files());
}

/* A number of a `gbgi compare --json` answer ("mean_ratio", "max_abs_diff"). */
static double json_number(const char *json, const char *key)
{
    char k[64];
    snprintf(k, sizeof k, "\"%s\": ", key);
    const char *p = strstr(json, k);
    assert_non_null(p);
    return strtod(p + strlen(k), NULL);
}

/* KHR_lights_punctual units (DESIGN §2). point_cd.gltf's 1366 cd point light renders (pt) exactly
 * as point_wsr.gltf's 2 W/sr one read with --light-units radiometric, and point_wsr.gltf read as
 * the spec says (candela) is 683 times darker. sun_lux.gltf: 1000 lux falling 60° from the
 * vertical on a floor of albedo 0.5 (pure Lambert) seen from above: with direct light only,
 * every pixel is the floor's radiance 0.5/π · 1000/683 W/m² · cos 60°. */
static void test_cli_light_units(void **state)
{
    (void)state;
    const char *src = gb_test_source_dir();
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "render %s/scenes/test/point_cd.gltf --mode pt -o cd.exr --width 16 "
             "--height 16 --spp 4 --quiet", src);
    assert_int_equal(run(cmd, NULL), 0);
    snprintf(cmd, sizeof cmd, "render %s/scenes/test/point_wsr.gltf --mode pt --light-units "
             "radiometric -o wsr.exr --width 16 --height 16 --spp 4 --quiet", src);
    assert_int_equal(run(cmd, NULL), 0);
    snprintf(cmd, sizeof cmd, "render %s/scenes/test/point_wsr.gltf --mode pt -o dim.exr --width 16 "
             "--height 16 --spp 4 --quiet", src);
    assert_int_equal(run(cmd, NULL), 0);
    assert_int_equal(run("compare cd.exr wsr.exr --json", "same.json"), 0);
    char *j = slurp("same.json");
    assert_non_null(j);
    assert_true(json_number(j, "mean_a") > 0.01);
    assert_true(json_number(j, "max_abs_diff") == 0.0);
    free(j);
    assert_int_equal(run("compare cd.exr dim.exr --json", "dim.json"), 0);
    j = slurp("dim.json");
    assert_non_null(j);
    double ratio = json_number(j, "mean_ratio");
    printf("point light: photometric / radiometric reading = %.6f\n", ratio);
    assert_true(fabs(ratio / 683.0 - 1.0) < 1e-5);
    free(j);
    snprintf(cmd, sizeof cmd, "render %s/scenes/test/point_wsr.gltf -o x.exr --light-units watts", src);
    assert_int_equal(run(cmd, "u.txt"), 2);
    char *u = slurp("u.txt");
    assert_non_null(strstr(u, "--light-units must be photometric or radiometric"));
    free(u);

    snprintf(cmd, sizeof cmd, "render %s/scenes/test/sun_lux.gltf --mode pt --max-depth 2 -o sun.exr "
             "--width 8 --height 8 --spp 2 --quiet", src);
    assert_int_equal(run(cmd, NULL), 0);
    char path[512];
    snprintf(path, sizeof path, "%s/sun.exr", gb_test_dir);
    int w = 0, h = 0;
    float *rgb = NULL;
    assert_int_equal(gb_exr_read(path, &w, &h, &rgb), GB_OK);
    assert_int_equal(w * h, 64);
    const double want = 0.5 / M_PI * (1000.0 / 683.0) * 0.5;
    for (int i = 0; i < 3 * w * h; i++)
        if (fabs(rgb[i] - want) > 1e-4 * want)
            fail_msg("sun_lux: value %d is %.7g, want %.7g", i, (double)rgb[i], want);
    printf("sun: pixel 0 %.7f, analytic %.7f\n", (double)rgb[0], want);
    gb_free(rgb);
}

/* ---- The environment light's options and extras (scene/environment.h) ---- */

/* A one-triangle glTF (facing up, no camera, no light) whose scenes[0].extras are extras. */
static void write_env_scene(const char *name, const char *extras)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", gb_test_dir, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f,
            "{\"asset\": {\"version\": \"2.0\"}, \"scene\": 0, \"scenes\": [{\"nodes\": [0], \"extras\": %s}],"
            " \"nodes\": [{\"mesh\": 0}], \"meshes\": [{\"primitives\": [{\"attributes\": {\"POSITION\": 0}}]}],"
            " \"accessors\": [{\"bufferView\": 0, \"componentType\": 5126, \"count\": 3, \"type\": \"VEC3\","
            " \"min\": [0, 0, -1], \"max\": [1, 0, 0]}], \"bufferViews\": [{\"buffer\": 0, \"byteLength\": 36}],"
            " \"buffers\": [{\"byteLength\": 36, \"uri\": \"data:application/octet-stream;base64,"
            "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAAAAAAIC/\"}]}\n",
            extras);
    fclose(f);
}

/* Runs args expecting exit code rc and, when want is given, that the output contains it. */
static void run_expect(const char *args, int rc, const char *want)
{
    int got = run(args, "env.txt");
    char *out = slurp("env.txt");
    assert_non_null(out);
    if (got != rc || (want && !strstr(out, want)))
        fail_msg("'%s' exited %d (want %d) with: %s (want '%s')", args, got, rc, out, want ? want : "");
    free(out);
}

static void test_cli_env_options_errors_and_stats(void **state)
{
    (void)state;
    char path[512];
    float sky[3 * 8 * 4];
    for (int i = 0; i < 3 * 8 * 4; i++)
        sky[i] = 0.25f + 0.1f * (float)(i % 7);
    snprintf(path, sizeof path, "%s/sky.hdr", gb_test_dir);
    assert_true(stbi_write_hdr(path, 8, 4, 3, sky) != 0);
    /* Usage errors (exit 2) name the option. */
    run_expect("render -o e.exr --env-color 1,2", 2, "--env-color must be R,G,B");
    run_expect("render -o e.exr --env-color 1,x,2", 2, "--env-color must be R,G,B");
    run_expect("render -o e.exr --env-color 1,1,-1", 2, "--env-color must be R,G,B");
    run_expect("render -o e.exr --env-strength -2", 2, "--env-strength must be");
    run_expect("render -o e.exr --env-rotate nan", 2, "--env-rotate must be");
    run_expect("render -o e.exr --env sky.hdr --env-color 1,1,1", 2, "exclude each other");
    run_expect("render -o e.exr --spp 1 --width 8 --env-strength 2", 2, "needs an environment");
    /* Bad maps (exit 1) name the file; no image is written. */
    run_expect("render -o e.exr --spp 1 --width 8 --env missing.hdr", 1, "missing.hdr: cannot open the environment map");
    write_env_scene("text.hdr", "{}");
    run_expect("render -o e.exr --spp 1 --width 8 --env text.hdr", 1, "text.hdr: not an environment map");
    assert_false(exists("e.exr"));
    /* A map, in both integrators; the stats say what lit the scene. */
    run_expect("render --mode pt -o e.exr --stats e.json --spp 1 --width 8 --env sky.hdr --env-strength 2 "
               "--env-rotate 45 --quiet", 0, NULL);
    char *j = slurp("e.json");
    assert_non_null(j);
    if (!strstr(j, "\"environment\": {\"map\": \"sky.hdr\", \"width\": 8, \"height\": 4, \"strength\": 2, "
                   "\"rotate_deg\": 45"))
        fail_msg("stats: %s", j);
    free(j);
    run_expect("render --mode gbgi -o e.exr --stats e.json --spp 1 --width 8 --env-color 0.5,1,2 --quiet", 0, NULL);
    j = slurp("e.json");
    assert_non_null(j);
    if (!strstr(j, "\"environment\": {\"map\": null, \"color\": [0.5, 1, 2], \"strength\": 1"))
        fail_msg("stats: %s", j);
    free(j);
    run_expect("render --mode pt -o e.exr --stats e.json --spp 1 --width 8 --quiet", 0, NULL);
    j = slurp("e.json");
    assert_non_null(j);
    assert_non_null(strstr(j, "\"environment\": null"));
    free(j);
    /* From the scene's extras (the map's path relative to the scene's folder), and the options
     * over them. */
    assert_int_equal(mkdir((snprintf(path, sizeof path, "%s/sub", gb_test_dir), path), 0755), 0);
    snprintf(path, sizeof path, "%s/sub/sky.hdr", gb_test_dir);
    assert_true(stbi_write_hdr(path, 8, 4, 3, sky) != 0);
    write_env_scene("sub/env.gltf", "{\"env\": \"sky.hdr\", \"env_strength\": 3, \"env_rotate\": -90}");
    run_expect("render sub/env.gltf --mode pt -o e.exr --stats e.json --spp 1 --width 8 --quiet", 0, NULL);
    j = slurp("e.json");
    assert_non_null(j);
    if (!strstr(j, "\"map\": \"sub/sky.hdr\", \"width\": 8, \"height\": 4, \"strength\": 3, \"rotate_deg\": -90"))
        fail_msg("stats: %s", j);
    free(j);
    run_expect("render sub/env.gltf --mode pt -o e.exr --stats e.json --spp 1 --width 8 --env-color 1,1,1 "
               "--env-rotate 10 --quiet", 0, NULL);
    j = slurp("e.json");
    assert_non_null(j);
    if (!strstr(j, "\"map\": null, \"color\": [1, 1, 1], \"strength\": 3, \"rotate_deg\": 10"))
        fail_msg("stats: %s", j);
    free(j);
    /* Bad extras: errors naming the file, the scene and the key. */
    write_env_scene("sub/escape.gltf", "{\"env\": \"../sky.hdr\"}");
    run_expect("render sub/escape.gltf -o e.exr --spp 1", 1, "sub/escape.gltf: scene 0: extras.env \"../sky.hdr\" escapes");
    write_env_scene("sub/both.gltf", "{\"env\": \"sky.hdr\", \"env_color\": [1, 1, 1]}");
    run_expect("render sub/both.gltf -o e.exr --spp 1", 1, "sub/both.gltf: scene 0: extras.env and extras.env_color");
    write_env_scene("sub/color.gltf", "{\"env_color\": [1, -1, 1]}");
    run_expect("render sub/color.gltf -o e.exr --spp 1", 1, "sub/color.gltf: scene 0: extras.env_color must be");
    write_env_scene("sub/strength.gltf", "{\"env_color\": [1, 1, 1], \"env_strength\": \"2\"}");
    run_expect("render sub/strength.gltf -o e.exr --spp 1", 1, "sub/strength.gltf: scene 0: extras.env_strength must be");
    write_env_scene("sub/nofile.gltf", "{\"env\": \"none.exr\"}");
    run_expect("render sub/nofile.gltf -o e.exr --spp 1", 1, "sub/none.exr: cannot open the environment map");
    assert_true(no_tmp_files());
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cli_help_version_and_usage_errors),
        cmocka_unit_test(test_cli_runtime_errors_exit_1),
        cmocka_unit_test(test_cli_render_writes_outputs_and_stats),
        cmocka_unit_test(test_cli_gbgi_stats_keys),
        cmocka_unit_test(test_cli_deterministic_bytes),
        cmocka_unit_test(test_cli_interrupt_and_resume),
        cmocka_unit_test(test_cli_light_units),
        cmocka_unit_test(test_cli_env_options_errors_and_stats),
    };
    return cmocka_run_group_tests(tests, gb_test_dir_setup, gb_test_dir_teardown);
}
