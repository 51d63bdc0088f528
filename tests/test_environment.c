/* SPDX-License-Identifier: MIT */
/* The environment light (scene/environment.h): its lat-long convention against Cycles' formula
 * written in Blender's axes, the rotation, chi² of its importance sampling against its pdf, the
 * pdf's normalisation and support, and reading maps from .hdr and .exr files, bad ones
 * included. */
#define GB_CHI2_ONLY
#include "test_sampling.c" /* the chi² machinery (gb_chi2_run) */
#undef GB_CHI2_ONLY

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>

#include "stb_image_write.h"

#include "core/alloc.h"
#include "core/log.h"
#include "image/exr.h"
#include "scene/environment.h"
#include "support/cli_run.h"
#include "support/scene_build.h"

#define NUM_CHI2 3
#ifdef GB_TEST_SANITIZE
#define CHI2_SAMPLES 250000 /* ASan+UBSan is ~3x slower: a weaker but still valid test */
#else
#define CHI2_SAMPLES 1000000
#endif

static char g_log[65536];

/* Runs with the log captured into g_log (warnings and errors). */
static FILE *log_begin(void)
{
    memset(g_log, 0, sizeof g_log);
    FILE *f = fmemopen(g_log, sizeof g_log - 1, "w");
    assert_non_null(f);
    gb_log_set_stream(f);
    return f;
}

static void log_end(FILE *f)
{
    fflush(f);
    gb_log_set_stream(stderr);
    fclose(f);
}

static gb_env_settings settings(float strength, float rotate_deg)
{
    gb_env_settings e;
    memset(&e, 0, sizeof e);
    e.strength = strength;
    e.rotate_deg = rotate_deg;
    e.set = GB_ENV_SET_MAP | GB_ENV_SET_STRENGTH | GB_ENV_SET_ROTATE;
    return e;
}

static gb_environment *make_map(int w, int h, const float *rgb, float rotate_deg)
{
    gb_env_settings e = settings(1.0f, rotate_deg);
    gb_environment *env = NULL;
    assert_int_equal(gb_environment_create("test", w, h, rgb, &e, &env), GB_OK);
    return env;
}

static gb_vec3 random_dir(gb_rng *rng)
{
    float u0 = gb_rng_float(rng), u1 = gb_rng_float(rng);
    return gb_sample_uniform_sphere(u0, u1);
}

static double wrap01(double x) { return x - floor(x); }

/* The convention, stated independently in Blender's frame: a glTF direction g is Blender's
 * b = (g.x, −g.z, g.y); Cycles' equirectangular lookup is u = 0.5 − atan2(b.y, b.x)/(2π),
 * v = 1 − acos(b.z)/π with v = 0 on the image's bottom row. So s must be u and t (the row
 * from the top) 1 − v, for every direction; and the named axes land where environment.h says. */
static void test_env_latlong_is_cycles_through_blender_axes(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(11, 0, 0);
    double worst = 0.0;
    for (int k = 0; k < 10000; k++) {
        gb_vec3 g = random_dir(&rng);
        double bx = g.x, by = -g.z, bz = g.y;
        double u = 0.5 - atan2(by, bx) / (2.0 * M_PI), v = 1.0 - acos(bz) / M_PI;
        float s, t;
        gb_environment_dir_to_st(g, &s, &t);
        double ds = fabs(wrap01(s - u + 0.5) - 0.5), dt = fabs(t - (1.0 - v));
        worst = fmax(worst, fmax(ds, dt));
        /* And the inverse mapping returns the direction. */
        gb_vec3 r = gb_environment_st_to_dir(s, t);
        worst = fmax(worst, gb_vec3_length(gb_vec3_sub(r, g)));
    }
    printf("lat-long against Cycles' formula in Blender's axes: worst difference %.3g\n", worst);
    assert_true(worst < 1e-5);
    const struct {
        gb_vec3 d;
        float s, t;
    } axes[] = {{{0, 1, 0}, -1.0f, 0.0f},  {{0, -1, 0}, -1.0f, 1.0f}, {{1, 0, 0}, 0.5f, 0.5f},
                {{0, 0, 1}, 0.75f, 0.5f}, {{0, 0, -1}, 0.25f, 0.5f}, {{-1, 0, 0}, 1.0f, 0.5f}};
    for (size_t i = 0; i < sizeof axes / sizeof axes[0]; i++) {
        float s, t;
        gb_environment_dir_to_st(axes[i].d, &s, &t);
        if (axes[i].s >= 0.0f)
            assert_true(fabs(wrap01(s - axes[i].s + 0.5) - 0.5) < 1e-6);
        assert_true(fabsf(t - axes[i].t) < 1e-6f);
    }
}

/* Row 0 of the map is the zenith and the image's centre column looks along +X: a map whose
 * top half is red and bottom half blue is red straight up, and a single bright texel is seen
 * brightest from its own centre's direction. */
static void test_env_row_zero_is_up(void **state)
{
    (void)state;
    const int w = 16, h = 8;
    float rgb[3 * 16 * 8];
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            float *p = &rgb[3 * (j * w + i)];
            p[0] = j < h / 2 ? 1.0f : 0.0f;
            p[1] = 0.0f;
            p[2] = j < h / 2 ? 0.0f : 1.0f;
        }
    rgb[3 * (5 * w + 11) + 1] = 50.0f; /* green texel at column 11, row 5 */
    gb_environment *e = make_map(w, h, rgb, 0.0f);
    gb_vec3 up = gb_environment_eval(e, gb_v3(0, 1, 0)), down = gb_environment_eval(e, gb_v3(0, -1, 0));
    assert_true(up.x == 1.0f && up.z == 0.0f);
    assert_true(down.z == 1.0f && down.x == 0.0f);
    gb_vec3 at = gb_environment_st_to_dir((11 + 0.5f) / w, (5 + 0.5f) / h);
    assert_true(fabsf(gb_environment_eval(e, at).y - 50.0f) < 1e-3f);
    /* Half a texel away the bilinear lookup has half of it. */
    gb_vec3 half = gb_environment_st_to_dir((11 + 1.0f) / w, (5 + 0.5f) / h);
    assert_true(fabsf(gb_environment_eval(e, half).y - 25.0f) < 1e-2f);
    gb_environment_free(e);
}

/* --env-rotate α is Blender's Mapping node Z rotation on the lookup vector: eval_α(d) =
 * eval_0(R d) with R the rotation by α about Blender's +Z, written here in Blender's axes. So
 * 360° is the identity and 180° mirrors the map through the up axis ((x, z) → (−x, −z)). */
static void test_env_rotation_is_blender_mapping_z(void **state)
{
    (void)state;
    const int w = 64, h = 32;
    float *rgb = gb_sb_sky_texels(w, h);
    gb_environment *e0 = make_map(w, h, rgb, 0.0f), *e360 = make_map(w, h, rgb, 360.0f),
                   *e180 = make_map(w, h, rgb, 180.0f), *e37 = make_map(w, h, rgb, 37.0f);
    gb_rng rng = gb_rng_init(5, 0, 0);
    double worst360 = 0.0, worst180 = 0.0, worst37 = 0.0;
    const double a = 37.0 * M_PI / 180.0;
    for (int k = 0; k < 20000; k++) {
        gb_vec3 d = random_dir(&rng);
        gb_vec3 l0 = gb_environment_eval(e0, d);
        double scale = 1e-3 + gb_vec3_max_comp(l0);
        worst360 = fmax(worst360, gb_vec3_max_comp(gb_vec3_sub(gb_environment_eval(e360, d), l0)) / scale);
        gb_vec3 m = gb_v3(-d.x, d.y, -d.z);
        gb_vec3 l180 = gb_environment_eval(e180, d), lm = gb_environment_eval(e0, m);
        worst180 = fmax(worst180, fabs(gb_vec3_max_comp(gb_vec3_sub(l180, lm))) / (1e-3 + gb_vec3_max_comp(lm)));
        /* Blender's Rz(α) on b = (g.x, −g.z, g.y), back to glTF. */
        double bx = d.x, by = -d.z, bz = d.y;
        double rx = bx * cos(a) - by * sin(a), ry = bx * sin(a) + by * cos(a);
        gb_vec3 r = gb_v3((float)rx, (float)bz, (float)-ry);
        gb_vec3 l37 = gb_environment_eval(e37, d), lr = gb_environment_eval(e0, r);
        worst37 = fmax(worst37, fabs(gb_vec3_max_comp(gb_vec3_sub(l37, lr))) / (1e-3 + gb_vec3_max_comp(lr)));
    }
    printf("rotation: worst relative difference 360° %.3g, 180° mirror %.3g, 37° Mapping Z %.3g\n", worst360,
           worst180, worst37);
    /* Float rounding of the rotated direction, through a lookup whose steepest texel step is
     * the sun's edge (~100 across a texel of 0.1 rad): 1e-3 relative is ~1e-5 rad. */
    assert_true(worst360 < 1e-3);
    assert_true(worst180 < 1e-3);
    assert_true(worst37 < 1e-3);
    gb_environment_free(e0);
    gb_environment_free(e360);
    gb_environment_free(e180);
    gb_environment_free(e37);
    free(rgb);
}

/* ---- chi²: the sampler against its own pdf ---- */

/* The chi² grid is θ×φ about +z with φ = atan2(y, x); the environment's is about +y with its
 * longitude atan2(z, x). Seen through c = (g.x, g.z, g.y) (a reflection: directions map one to
 * one, pdfs are unchanged) the two grids coincide, so that texel edges (a 16 × 8 map: 10 chi²
 * cells a texel each way) fall on cell edges and each cell's pdf·sin θ is constant. */
static gb_vec3 swap_yz(gb_vec3 d) { return gb_v3(d.x, d.z, d.y); }

static int env_chi2_sample(void *ctx, gb_rng *rng, gb_vec3 *w)
{
    const gb_environment *e = ctx;
    float u0 = gb_rng_float(rng), u1 = gb_rng_float(rng), pdf;
    gb_vec3 d, le;
    if (!gb_environment_sample(e, u0, u1, &d, &le, &pdf))
        return 0;
    *w = swap_yz(d);
    return 1;
}

static double env_chi2_pdf(void *ctx, gb_vec3 w) { return gb_environment_pdf(ctx, swap_yz(w)); }

/* A 16 × 8 map with structure in both directions, a black band (where the pdf must be 0:
 * no sample may land there) and one very bright texel. */
static float *chi2_map(int w, int h)
{
    float *rgb = malloc(sizeof(float) * 3 * w * h);
    assert_non_null(rgb);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            float *p = &rgb[3 * (j * w + i)];
            float v = 0.2f + (float)((i * 7 + j * 3) % 5) + 0.3f * (float)j;
            if (i >= 3 && i <= 5)
                v = 0.0f; /* columns 3-5 black; their filtered weight is 0 only for column 4 */
            p[0] = v;
            p[1] = 0.5f * v;
            p[2] = 0.25f * v;
        }
    rgb[3 * (2 * w + 12)] = 400.0f;
    return rgb;
}

static void test_env_sampling_chi2(void **state)
{
    (void)state;
    float *rgb = chi2_map(16, 8);
    gb_environment *e = make_map(16, 8, rgb, 0.0f);
    /* Turned by 90° (4 texels): the texel edges stay on chi² cell edges. */
    gb_environment *r = make_map(16, 8, rgb, 90.0f);
    gb_env_settings c = settings(2.0f, 0.0f);
    c.set = GB_ENV_SET_COLOR | GB_ENV_SET_STRENGTH;
    c.color[0] = 0.5f;
    c.color[1] = 1.0f;
    c.color[2] = 0.25f;
    gb_environment *u = NULL;
    assert_int_equal(gb_environment_create("test", 0, 0, NULL, &c, &u), GB_OK);
    assert_true(gb_chi2_run("env map 16x8", env_chi2_sample, env_chi2_pdf, e, CHI2_SAMPLES, 4, 1, NUM_CHI2));
    assert_true(gb_chi2_run("env map 16x8 turned 90", env_chi2_sample, env_chi2_pdf, r, CHI2_SAMPLES, 4, 2, NUM_CHI2));
    assert_true(gb_chi2_run("env constant colour", env_chi2_sample, env_chi2_pdf, u, CHI2_SAMPLES, 4, 3, NUM_CHI2));
    gb_environment_free(e);
    gb_environment_free(r);
    gb_environment_free(u);
    free(rgb);
}

/* ∫ pdf dω = 1 (a midpoint rule on a θ×φ grid whose cells tile the texels, where pdf·sin θ is
 * constant: exact up to rounding), on a turned map too; every sample's returned pdf and
 * radiance are the pdf and the radiance of its direction; and wherever the map lights a
 * direction, the pdf there is positive (no light the sampler cannot find). */
static void test_env_pdf_normalised_consistent_positive(void **state)
{
    (void)state;
    const int w = 64, h = 32;
    float *rgb = gb_sb_sky_texels(w, h);
    float *sparse = calloc(3 * 16 * 8, sizeof(float));
    assert_non_null(sparse);
    sparse[3 * (1 * 16 + 3)] = 5.0f; /* two lit texels of an otherwise black map */
    sparse[3 * (6 * 16 + 9) + 2] = 1.0f;
    gb_environment *maps[3] = {make_map(w, h, rgb, 23.0f), make_map(16, 8, sparse, 0.0f), NULL};
    gb_env_settings c = settings(1.0f, 0.0f);
    c.set = GB_ENV_SET_COLOR;
    c.color[0] = c.color[1] = c.color[2] = 1.0f;
    assert_int_equal(gb_environment_create("test", 0, 0, NULL, &c, &maps[2]), GB_OK);
    for (int m = 0; m < 3; m++) {
        const gb_environment *e = maps[m];
        /* Cells of a θ×φ grid about the map's axis, 20 a texel each way, starting at the map's
         * turned seam: every texel edge is a cell edge. */
        const int nt = 20 * (e->height ? e->height : 50), np = 20 * (e->width ? e->width : 100);
        const double a = e->settings.rotate_deg * M_PI / 180.0;
        double sum = 0.0;
        for (int it = 0; it < nt; it++) {
            double th = M_PI * (it + 0.5) / nt, st = sin(th);
            for (int ip = 0; ip < np; ip++) {
                double ph = a + 2.0 * M_PI * (ip + 0.5) / np;
                gb_vec3 d = gb_v3((float)(st * cos(ph)), (float)cos(th), (float)(st * sin(ph)));
                sum += gb_environment_pdf(e, d) * st * (M_PI / nt) * (2.0 * M_PI / np);
            }
        }
        gb_rng rng = gb_rng_init(17 + (uint64_t)m, 0, 0);
        /* The radiance is compared relative to the map's brightest texel: the sample's own
         * (s, t) and those recomputed from its direction differ by rounding (~1e-6), which the
         * bilinear lookup's slope turns into a difference proportional to the texels. */
        double worst_le = 0.0, peak = gb_vec3_max_comp(gb_v3(e->color[0], e->color[1], e->color[2]));
        for (size_t i = 0; i < 3 * (size_t)e->width * (size_t)e->height; i++)
            peak = fmax(peak, e->rgb[i]);
        int unlit_found = 0, pdf_off = 0, drawn = 0;
        for (int k = 0; k < 100000; k++) {
            gb_vec3 d, le;
            float pdf;
            float u0 = gb_rng_float(&rng), u1 = gb_rng_float(&rng);
            if (gb_environment_sample(e, u0, u1, &d, &le, &pdf)) {
                drawn++;
                pdf_off += !(fabs(gb_environment_pdf(e, d) / pdf - 1.0) < 1e-3);
                gb_vec3 ev = gb_environment_eval(e, d);
                gb_vec3 diff = gb_vec3_sub(ev, le);
                worst_le = fmax(worst_le, fmax(gb_vec3_max_comp(diff), -gb_vec3_max_comp(gb_vec3_neg(diff))) / peak);
            }
            gb_vec3 r = random_dir(&rng);
            if (gb_vec3_max_comp(gb_environment_eval(e, r)) > 0.0f && !(gb_environment_pdf(e, r) > 0.0f))
                unlit_found++;
        }
        printf("env %d: integral of the pdf %.6f; %d of %d samples' pdf differ from pdf(), radiance from eval() by "
               "%.3g at worst; %d lit directions with pdf 0\n", m, sum, pdf_off, drawn, worst_le, unlit_found);
        assert_true(fabs(sum - 1.0) < 1e-4);
        /* A sample within float rounding of a texel edge may land in its neighbour (another
         * pdf): a few in 10⁵ at most, nothing more. */
        assert_true(drawn > 90000 && pdf_off < 10);
        assert_true(worst_le < 1e-4);
        assert_int_equal(unlit_found, 0);
        gb_environment_free(maps[m]);
    }
    free(rgb);
    free(sparse);
}

/* The same map through a Radiance .hdr file (stb_image_write; RGBE keeps 8 bits of mantissa
 * under the texel's largest channel's exponent, so within 1% of that channel) and an OpenEXR file (float: exact), row 0 staying the top row; and strength
 * multiplies. */
static void test_env_reads_hdr_and_exr(void **state)
{
    (void)state;
    const int w = 8, h = 4;
    float rgb[3 * 8 * 4];
    for (int i = 0; i < 3 * w * h; i++)
        rgb[i] = 0.05f + 0.37f * (float)(i % 11) + (i < 3 * w ? 3.0f : 0.0f); /* the top row bright */
    char hdr[512], exr[512];
    snprintf(hdr, sizeof hdr, "%s/map.hdr", gb_test_dir);
    snprintf(exr, sizeof exr, "%s/map.exr", gb_test_dir);
    assert_true(stbi_write_hdr(hdr, w, h, 3, rgb) != 0);
    assert_int_equal(gb_exr_write(exr, w, h, rgb, NULL, 0), GB_OK);
    for (int f = 0; f < 2; f++) {
        gb_env_settings s = settings(2.0f, 0.0f);
        snprintf(s.map, sizeof s.map, "%s", f ? exr : hdr);
        gb_environment *e = NULL;
        assert_int_equal(gb_environment_load(&s, &e), GB_OK);
        assert_int_equal(e->width, w);
        assert_int_equal(e->height, h);
        /* Relative to the texel's largest channel: RGBE's exponent is the texel's. */
        double worst = 0.0;
        for (int i = 0; i < 3 * w * h; i++) {
            const float *t = &rgb[3 * (i / 3)];
            worst = fmax(worst, fabs(e->rgb[i] - 2.0f * rgb[i]) / (2.0f * fmaxf(t[0], fmaxf(t[1], t[2]))));
        }
        printf("%s: worst texel difference %.3g\n", f ? "exr" : "hdr", worst);
        assert_true(worst < (f ? 1e-7 : 1e-2));
        gb_environment_free(e);
    }
}

/* Writes contents (NULL: nothing, the file is left missing) to gb_test_dir/name, loads it as a
 * map and expects status st, no environment and want in the log. */
static void expect_bad_map(const char *name, const char *contents, gb_status st, const char *want)
{
    gb_env_settings s = settings(1.0f, 0.0f);
    snprintf(s.map, sizeof s.map, "%s/%s", gb_test_dir, name);
    if (contents) {
        FILE *f = fopen(s.map, "w");
        assert_non_null(f);
        fputs(contents, f);
        fclose(f);
    }
    gb_environment *e = (gb_environment *)&s; /* must come back NULL */
    FILE *lf = log_begin();
    assert_int_equal(gb_environment_load(&s, &e), st);
    assert_null(e);
    log_end(lf);
    if (!strstr(g_log, want))
        fail_msg("log lacks '%s': %s", want, g_log);
}

/* Bad maps: a missing file, a file that is neither format, a truncated .hdr (a valid header
 * over missing pixels), a NaN and an infinite texel: each an error naming the file (and the
 * texel), no environment; negative texels are clamped to 0 with a warning that counts them. */
static void test_env_bad_maps(void **state)
{
    (void)state;
    char path[512];
    expect_bad_map("none.hdr", NULL, GB_IO, "none.hdr: cannot open the environment map");
    expect_bad_map("text.hdr", "this is not an image\n", GB_UNSUPPORTED, "text.hdr: not an environment map");
    expect_bad_map("cut.hdr", "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 64 +X 128\n", GB_UNSUPPORTED,
                   "cut.hdr: cannot decode");
    gb_env_settings s = settings(1.0f, 0.0f);
    gb_environment *e = NULL;
    FILE *lf;

    float rgb[3 * 4 * 2];
    for (int i = 0; i < 24; i++)
        rgb[i] = 1.0f;
    rgb[3 * (1 * 4 + 2) + 1] = NAN;
    snprintf(path, sizeof path, "%s/nan.exr", gb_test_dir);
    assert_int_equal(gb_exr_write(path, 4, 2, rgb, NULL, 0), GB_OK);
    snprintf(s.map, sizeof s.map, "%s", path);
    lf = log_begin();
    assert_int_equal(gb_environment_load(&s, &e), GB_RANGE);
    assert_null(e);
    assert_non_null(strstr(g_log, "nan.exr: texel (2, 1) channel G is NaN"));
    log_end(lf);

    rgb[3 * (1 * 4 + 2) + 1] = INFINITY;
    lf = log_begin();
    assert_int_equal(gb_environment_create("inf-map", 4, 2, rgb, &s, &e), GB_RANGE);
    assert_null(e);
    assert_non_null(strstr(g_log, "inf-map: texel (2, 1) channel G is infinite"));
    log_end(lf);

    rgb[3 * (1 * 4 + 2) + 1] = -0.5f;
    rgb[0] = -1e-3f;
    lf = log_begin();
    assert_int_equal(gb_environment_create("neg-map", 4, 2, rgb, &s, &e), GB_OK);
    assert_non_null(strstr(g_log, "neg-map: 2 negative texel value(s) clamped to 0 (the first at texel (0, 0))"));
    log_end(lf);
    assert_true(e->rgb[0] == 0.0f && e->rgb[3 * (1 * 4 + 2) + 1] == 0.0f);
    gb_environment_free(e);

    /* Strength or rotation with nothing to act on. */
    gb_env_settings none, over;
    memset(&none, 0, sizeof none);
    memset(&over, 0, sizeof over);
    over.set = GB_ENV_SET_STRENGTH;
    over.strength = 2.0f;
    gb_env_settings out;
    lf = log_begin();
    assert_int_equal(gb_env_settings_merge(&none, &over, &out), GB_USAGE);
    assert_non_null(strstr(g_log, "needs an environment"));
    log_end(lf);
}

/* Merging the scene's extras with the options: each given option replaces its field, and a
 * map and a colour replace each other. */
static void test_env_settings_merge(void **state)
{
    (void)state;
    gb_env_settings ex, cli, out;
    memset(&ex, 0, sizeof ex);
    memset(&cli, 0, sizeof cli);
    strcpy(ex.map, "scene/sky.hdr");
    ex.strength = 3.0f;
    ex.rotate_deg = 10.0f;
    ex.set = GB_ENV_SET_MAP | GB_ENV_SET_STRENGTH | GB_ENV_SET_ROTATE;
    cli.rotate_deg = -90.0f;
    cli.set = GB_ENV_SET_ROTATE;
    assert_int_equal(gb_env_settings_merge(&ex, &cli, &out), GB_OK);
    assert_string_equal(out.map, "scene/sky.hdr");
    assert_true(out.strength == 3.0f && out.rotate_deg == -90.0f);
    cli.color[0] = cli.color[1] = cli.color[2] = 0.5f;
    cli.set |= GB_ENV_SET_COLOR;
    assert_int_equal(gb_env_settings_merge(&ex, &cli, &out), GB_OK);
    assert_true((out.set & GB_ENV_SET_COLOR) && !(out.set & GB_ENV_SET_MAP));
    assert_true(out.color[1] == 0.5f && out.strength == 3.0f);
}

/* The k-th allocation fails (core/alloc.h's hook), for every k of loading a .hdr map: each
 * load ends in GB_OK or a clean GB_NOMEM with no environment, and nothing leaks (the asan
 * preset runs this with LeakSanitizer). */
static void test_env_load_survives_every_failed_allocation(void **state)
{
    (void)state;
    float *sky = gb_sb_sky_texels(16, 8);
    gb_env_settings s = settings(1.0f, 10.0f);
    snprintf(s.map, sizeof s.map, "%s/fault.hdr", gb_test_dir);
    assert_true(stbi_write_hdr(s.map, 16, 8, 3, sky) != 0);
    free(sky);
    long before = gb_fault_count();
    gb_environment *e = NULL;
    assert_int_equal(gb_environment_load(&s, &e), GB_OK);
    gb_environment_free(e);
    long n = gb_fault_count() - before;
    assert_true(n >= 5); /* texels read, texels kept, three sampling tables, the struct */
    FILE *lf = log_begin();
    int nomem = 0;
    for (long k = 1; k <= n; k++) {
        gb_fault_set(k);
        gb_status st = gb_environment_load(&s, &e);
        gb_fault_set(0);
        assert_true(st == GB_OK || st == GB_NOMEM);
        if (st == GB_NOMEM) {
            assert_null(e);
            nomem++;
        }
        gb_environment_free(e);
        e = NULL;
    }
    log_end(lf);
    printf("failing each of %ld allocations of a map's load: %d NOMEM\n", n, nomem);
    assert_int_equal(nomem, n);
}

int main(void)
{
    gb_log_set_level(GB_LOG_WARN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_env_latlong_is_cycles_through_blender_axes),
        cmocka_unit_test(test_env_row_zero_is_up),
        cmocka_unit_test(test_env_rotation_is_blender_mapping_z),
        cmocka_unit_test(test_env_sampling_chi2),
        cmocka_unit_test(test_env_pdf_normalised_consistent_positive),
        cmocka_unit_test(test_env_reads_hdr_and_exr),
        cmocka_unit_test(test_env_bad_maps),
        cmocka_unit_test(test_env_settings_merge),
        cmocka_unit_test(test_env_load_survives_every_failed_allocation),
    };
    return cmocka_run_group_tests(tests, gb_test_dir_setup, gb_test_dir_teardown);
}
