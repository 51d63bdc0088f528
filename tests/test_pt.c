/* SPDX-License-Identifier: MIT */
/* The path tracer against analytic answers (pbrt-v4's integrators_test in spirit). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"
#include "image/film.h"
#include "scene/environment.h"
#include "support/scene_build.h"
#include "trace/camera.h"
#include "trace/render.h"
#include "trace/tracer.h"

typedef struct image_mean {
    double mean[3];
    double stderr_[3]; /* standard error of the mean over pixels */
} image_mean;

static void render_er(const gb_scene *s, int w, int h, uint32_t spp, int depth, int threads, uint64_t seed,
                      uint32_t emit_rays, gb_film *film)
{
    gb_tracer *tr = NULL;
    assert_int_equal(gb_tracer_create(s, &tr), GB_OK);
    gb_render_opts o = {0};
    o.width = w;
    o.height = h;
    o.spp = spp;
    o.max_depth = depth;
    o.threads = threads;
    o.seed = seed;
    o.quiet = 1;
    o.emit_rays = emit_rays;
    assert_int_equal(gb_film_init(film, w, h), GB_OK);
    gb_render_stats st;
    assert_int_equal(gb_pt_render(tr, &o, film, &st), GB_OK);
    assert_int_equal(st.spp, spp);
    assert_int_equal(st.nonfinite, 0);
    gb_tracer_destroy(tr);
}

static void render(const gb_scene *s, int w, int h, uint32_t spp, int depth, int threads, uint64_t seed,
                   gb_film *film)
{
    render_er(s, w, h, spp, depth, threads, seed, 0, film);
}

static image_mean film_mean(const gb_film *f)
{
    image_mean m;
    size_t n = (size_t)f->width * f->height;
    for (int c = 0; c < 3; c++) {
        double s = 0.0, s2 = 0.0;
        for (size_t i = 0; i < n; i++) {
            double v = f->sum[3 * i + c] / (double)f->spp;
            s += v;
            s2 += v * v;
        }
        m.mean[c] = s / n;
        double var = s2 / n - m.mean[c] * m.mean[c];
        m.stderr_[c] = sqrt(var > 0.0 ? var / n : 0.0);
    }
    return m;
}

/* pbrt-v4: camera inside a unit sphere with Kd = 0.5 and a point light of intensity π at the
 * centre. Direct radiance is Kd/π · π/r² = 0.5 everywhere, and the interreflections of a closed
 * uniform enclosure sum to 0.5/(1 − 0.5) = 1. The icosphere (level 5) has all vertices on the
 * sphere and faces at most 2e-4 inside it, so the tessellation error is well under 0.1%. */
static void test_pt_pbrt_sphere_radiance_one(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_new();
    const float c[3] = {0, 0, 0}, fwd[3] = {0, 0, -1}, up[3] = {0, 1, 0};
    uint32_t m = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    gb_sb_icosphere(s, c, 1.0f, 5, m, 1, 1);
    gb_sb_camera(s, c, fwd, up, 1.0f);
    gb_sb_point_light(s, c, (float)M_PI, (float)M_PI, (float)M_PI);
    gb_sb_finish(s);
    gb_film film;
    render(s, 24, 24, 128, 1000, 2, 1, &film);
    image_mean im = film_mean(&film);
    for (int k = 0; k < 3; k++) {
        printf("pbrt sphere: channel %d mean %.5f (stderr %.5f)\n", k, im.mean[k], im.stderr_[k]);
        /* 0.5% as in the issue; the estimator's own standard error is ~0.1%. */
        assert_true(fabs(im.mean[k] - 1.0) < 0.005);
    }
    gb_film_cleanup(&film);
    gb_sb_free(s);
}

/* Closed furnace: every wall emits Le (both faces) and reflects with albedo ρ, so the radiance is
 * the same everywhere and solves L = Le + ρL: L = Le/(1 − ρ). The camera sits inside. Flat
 * normals: with interpolated normals the directions between the shading and the geometric
 * hemisphere are (rightly) absorbed, and the enclosure would no longer conserve energy. */
static void furnace(float rho, float le, uint32_t spp, double tol)
{
    gb_scene *s = gb_sb_new();
    const float c[3] = {0, 0, 0}, fwd[3] = {0.3f, 0.2f, -1}, up[3] = {0, 1, 0};
    uint32_t m = gb_sb_add_material(s, gb_sb_lambert(rho, rho, rho, le, le, le, 1));
    gb_sb_icosphere(s, c, 1.0f, 2, m, 1, 0);
    gb_sb_camera(s, c, fwd, up, 1.2f);
    gb_sb_finish(s);
    gb_film film;
    render(s, 16, 16, spp, 100000, 2, 7, &film);
    image_mean im = film_mean(&film);
    double expect = le / (1.0 - rho);
    for (int k = 0; k < 3; k++) {
        printf("furnace rho=%.2f: channel %d mean %.5f expect %.5f (stderr %.5f)\n", rho, k, im.mean[k], expect,
               im.stderr_[k]);
        assert_true(fabs(im.mean[k] / expect - 1.0) < tol);
    }
    gb_film_cleanup(&film);
    gb_sb_free(s);
}

/* Tolerances: the mean's relative standard error (printed) measured 0.25% for ρ = 0.8 at 256 spp
 * and 0.5% for ρ = 0.95 at 128 spp; each bound is about 4 standard errors. */
static void test_pt_furnace_rho_08(void **state)
{
    (void)state;
    furnace(0.8f, 0.5f, 256, 0.01);
}

static void test_pt_furnace_rho_095(void **state)
{
    (void)state;
    furnace(0.95f, 0.25f, 128, 0.02);
}

/* Irradiance at x (on a plane with normal n) from a Lambertian polygon of radiance Le:
 * Lambert's contour formula E = Le/2 · Σ_i θ_i (n · ĝ_i), ĝ_i the unit normal of the plane
 * through x, v_i, v_{i+1}. */
static double polygon_irradiance(const double *x, const double *n, const double (*v)[3], int nv, double le)
{
    double sum = 0.0;
    for (int i = 0; i < nv; i++) {
        double a[3], b[3];
        for (int k = 0; k < 3; k++) {
            a[k] = v[i][k] - x[k];
            b[k] = v[(i + 1) % nv][k] - x[k];
        }
        double la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        for (int k = 0; k < 3; k++) {
            a[k] /= la;
            b[k] /= lb;
        }
        double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        double theta = acos(d > 1.0 ? 1.0 : (d < -1.0 ? -1.0 : d));
        double g[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
        double lg = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        if (lg > 0.0)
            sum += theta * (g[0] * n[0] + g[1] * n[1] + g[2] * n[2]) / lg;
    }
    return 0.5 * le * fabs(sum);
}

/* Direct lighting only (D = 2): a 1×1 square light of radiance 1 at height 1 over a large
 * Lambertian floor (ρ = 0.5). The floor's radiance is ρ/π·E(x) with E from Lambert's formula,
 * averaged over each pixel's footprint (4×4 sub-samples). */
static void test_pt_direct_square_light(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_new();
    uint32_t floor_m = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    uint32_t light_m = gb_sb_add_material(s, gb_sb_lambert(0, 0, 0, 1, 1, 1, 0));
    const float f0[3] = {-5, 0, -5}, f1[3] = {-5, 0, 5}, f2[3] = {5, 0, 5}, f3[3] = {5, 0, -5};
    gb_sb_quad(s, f0, f1, f2, f3, floor_m);
    const float l0[3] = {-0.5f, 1, -0.5f}, l1[3] = {0.5f, 1, -0.5f}, l2[3] = {0.5f, 1, 0.5f}, l3[3] = {-0.5f, 1, 0.5f};
    gb_sb_quad(s, l0, l1, l2, l3, light_m);
    const float cam[3] = {0.1f, 0.8f, 0.05f}, fwd[3] = {0, -1, 0}, up[3] = {0, 0, -1};
    gb_sb_camera(s, cam, fwd, up, (float)(M_PI / 2));
    gb_sb_finish(s);
    const int w = 16, h = 16;
    gb_film film;
    render(s, w, h, 2048, 2, 2, 3, &film);

    gb_view view;
    gb_view_init(&view, &s->cameras[0], w, h);
    const double lv[4][3] = {{-0.5, 1, -0.5}, {0.5, 1, -0.5}, {0.5, 1, 0.5}, {-0.5, 1, 0.5}};
    const double n[3] = {0, 1, 0};
    double sum_img = 0.0, sum_ref = 0.0, worst = 0.0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double ref = 0.0;
            for (int j = 0; j < 4; j++)
                for (int i = 0; i < 4; i++) {
                    gb_vec3 d = gb_view_ray_dir(&view, x + (i + 0.5f) / 4, y + (j + 0.5f) / 4);
                    double t = -cam[1] / d.y;
                    double p[3] = {cam[0] + t * d.x, 0.0, cam[2] + t * d.z};
                    ref += 0.5 / M_PI * polygon_irradiance(p, n, lv, 4, 1.0) / 16.0;
                }
            double v = film.sum[3 * (y * w + x)] / film.spp;
            sum_img += v;
            sum_ref += ref;
            double rel = fabs(v / ref - 1.0);
            worst = rel > worst ? rel : worst;
        }
    printf("direct: image mean %.6f, analytic %.6f, worst pixel %.3f%%\n", sum_img / (w * h), sum_ref / (w * h),
           100 * worst);
    /* 0.5% on the mean (standard error ~0.05% at 524k samples); 5% per pixel: the noisiest
     * (darkest) pixel measured 3.5% at 2048 spp. */
    assert_true(fabs(sum_img / sum_ref - 1.0) < 0.005);
    assert_true(worst < 0.05);
    gb_film_cleanup(&film);
    gb_sb_free(s);
}

/* --emit-rays (gb_emission_rays): the emission seen directly, estimated with K camera rays per
 * sample, is the same integral with less coverage noise. Camera rays only (max depth 1), so
 * the image is exactly that emission: a light square seen at an angle, its outline crossing
 * pixels. Over 8 seeds at 8 spp, K = 8 must agree with a 4096-spp K = 1 render within 4
 * standard errors (pixel by pixel and on the mean) and its per-pixel variance, summed over the
 * image, must be under a quarter of K = 1's (K times the rays; measured 0.05, since the extra
 * rays are stratified too). */
static void test_pt_emit_rays_same_mean_less_noise(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_light_square_scene();
    const int w = 12, h = 12, seeds = 8;
    const size_t n = (size_t)w * h;
    gb_film ref;
    render_er(s, w, h, 4096, 1, 2, 99, 1, &ref);
    double var[2] = {0, 0}, worst_z = 0.0, mean_diff = 0.0, mean_se2 = 0.0;
    for (int e = 0; e < 2; e++) {
        double *m = calloc(n, sizeof(double)), *m2 = calloc(n, sizeof(double));
        assert_non_null(m);
        assert_non_null(m2);
        for (int k = 0; k < seeds; k++) {
            gb_film f;
            render_er(s, w, h, 8, 1, 2, 1000 + (uint64_t)k, e ? 8u : 1u, &f);
            for (size_t i = 0; i < n; i++) {
                double v = f.sum[3 * i] / f.spp;
                m[i] += v / seeds;
                m2[i] += v * v / seeds;
            }
            gb_film_cleanup(&f);
        }
        for (size_t i = 0; i < n; i++) {
            double vi = (m2[i] - m[i] * m[i]) * seeds / (seeds - 1.0);
            vi = vi > 0.0 ? vi : 0.0;
            var[e] += vi;
            if (e == 1) {
                double r = ref.sum[3 * i] / ref.spp;
                /* The reference's own variance at 4096 spp: K = 1's per-sample variance / 4096. */
                double se = sqrt(vi / seeds + 1e-12);
                double z = fabs(m[i] - r) / (se + 1e-3 * r + 1e-6);
                worst_z = z > worst_z ? z : worst_z;
                mean_diff += (m[i] - r) / n;
                mean_se2 += vi / seeds / ((double)n * n);
            }
        }
        free(m);
        free(m2);
    }
    printf("emit rays: summed pixel variance K=1 %.4g, K=8 %.4g (ratio %.3f); worst |z| %.2f, mean diff %.3g (se %.3g)\n",
           var[0], var[1], var[1] / var[0], worst_z, mean_diff, sqrt(mean_se2));
    assert_true(var[0] > 0.0);
    assert_true(var[1] < 0.25 * var[0]);
    assert_true(worst_z < 4.0);
    assert_true(fabs(mean_diff) < 4.0 * sqrt(mean_se2) + 1e-4);
    gb_film_cleanup(&ref);
    gb_sb_free(s);
}

/* A small box with a light, rendered with 1 and 2 threads: the sums must be bit-identical. */
static void test_pt_deterministic_across_threads(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_new();
    uint32_t white = gb_sb_add_material(s, gb_sb_lambert(0.7f, 0.7f, 0.7f, 0, 0, 0, 0));
    uint32_t light = gb_sb_add_material(s, gb_sb_lambert(0, 0, 0, 5, 5, 5, 0));
    const float c[3] = {0, 0, 0};
    gb_sb_icosphere(s, c, 1.0f, 1, white, 1, 1);
    const float l0[3] = {-0.2f, 0.9f, -0.2f}, l1[3] = {0.2f, 0.9f, -0.2f}, l2[3] = {0.2f, 0.9f, 0.2f},
                l3[3] = {-0.2f, 0.9f, 0.2f};
    gb_sb_quad(s, l0, l1, l2, l3, light);
    const float fwd[3] = {0, 0, -1}, up[3] = {0, 1, 0};
    gb_sb_camera(s, c, fwd, up, 1.0f);
    gb_sb_finish(s);
    gb_film a, b;
    render(s, 19, 13, 8, 32, 1, 5, &a);
    render(s, 19, 13, 8, 32, 2, 5, &b);
    assert_memory_equal(a.sum, b.sum, sizeof(double) * 3 * 19 * 13);
    gb_film_cleanup(&b);
    /* And the seed matters: another seed gives another image. */
    gb_film c2;
    render(s, 19, 13, 8, 32, 2, 6, &c2);
    assert_true(memcmp(a.sum, c2.sum, sizeof(double) * 3 * 19 * 13) != 0);
    gb_film_cleanup(&c2);
    gb_film_cleanup(&a);
    gb_sb_free(s);
}

/* ---- The environment light (scene/environment.h) ---- */

/* The mean of the film (one channel) and the standard error of one pixel's value, from the
 * spread of the pixels: every pixel of these scenes has the same expected value. */
static void film_channel(const gb_film *f, int c, double *mean, double *pixel_sd)
{
    size_t n = (size_t)f->width * f->height;
    double s = 0.0, s2 = 0.0;
    for (size_t i = 0; i < n; i++) {
        double v = f->sum[3 * i + c] / (double)f->spp;
        s += v;
        s2 += v * v;
    }
    *mean = s / n;
    double var = s2 / n - *mean * *mean;
    *pixel_sd = sqrt(var > 0.0 ? var : 0.0);
}

/* Under a uniform sky of radiance L, the plane's irradiance is π·L and its radiance exactly ρ·L
 * (ρ/π · π·L), whatever the depth. Each channel's image mean must be within 4 standard errors
 * of it (the pixels are independent estimates of the same value) and within 1%. */
static void test_pt_env_plane_under_uniform_sky(void **state)
{
    (void)state;
    const float rho[3] = {0.8f, 0.5f, 0.2f}, L[3] = {1.0f, 2.0f, 0.5f}, strength = 1.5f;
    gb_scene *s = gb_sb_sky_plane_scene(rho[0], rho[1], rho[2]);
    gb_sb_environment(s, 0, 0, NULL, L, strength, 0.0f);
    gb_film film;
    render(s, 16, 16, 64, 32, 2, 3, &film);
    for (int c = 0; c < 3; c++) {
        double mean, sd, expect = rho[c] * L[c] * strength;
        film_channel(&film, c, &mean, &sd);
        double se = sd / 16.0;
        printf("plane under a uniform sky: channel %d mean %.5f expect %.5f (se %.5f)\n", c, mean, expect, se);
        assert_true(fabs(mean - expect) < 4.0 * se + 1e-6);
        assert_true(fabs(mean / expect - 1.0) < 0.01);
    }
    gb_film_cleanup(&film);
    gb_sb_free(s);
}

/* Under the test sky the plane's radiance is ρ/π·E: NEE's importance sampling of the map, its
 * MIS with BSDF sampling and the sun (half of E from 0.1% of the sphere) together. Within 4
 * standard errors and 1%. */
static void test_pt_env_plane_under_map(void **state)
{
    (void)state;
    const float rho[3] = {0.6f, 0.6f, 0.6f};
    gb_scene *s = gb_sb_sky_plane_scene(rho[0], rho[1], rho[2]);
    float *sky = gb_sb_sky_texels(64, 32);
    gb_sb_environment(s, 64, 32, sky, NULL, 1.0f, 30.0f);
    double E[3];
    gb_sb_env_irradiance_up(s->env, E);
    gb_film film;
    render(s, 16, 16, 64, 32, 2, 4, &film);
    for (int c = 0; c < 3; c++) {
        double mean, sd, expect = rho[c] / M_PI * E[c];
        film_channel(&film, c, &mean, &sd);
        double se = sd / 16.0;
        printf("plane under the sky map: channel %d mean %.5f expect %.5f (se %.5f, pixel sd %.4f)\n", c, mean,
               expect, se, sd);
        assert_true(fabs(mean - expect) < 4.0 * se);
        assert_true(fabs(mean / expect - 1.0) < 0.01);
    }
    gb_film_cleanup(&film);
    free(sky);
    gb_sb_free(s);
}

/* White furnace: a faceted sphere (flat normals: convex, every facet sees its whole upper
 * hemisphere of sky and nothing of the sphere) of albedo 1 under a uniform sky L vanishes,
 * every pixel, sphere or sky behind it, is L; through --emit-rays 4 too (the sky seen directly
 * by the extra camera rays). Within 4 standard errors and 0.5%, and no pixel off by 5%. */
static void test_pt_env_white_furnace_sphere(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_new();
    uint32_t m = gb_sb_add_material(s, gb_sb_lambert(1, 1, 1, 0, 0, 0, 0));
    const float c[3] = {0, 0, 0}, eye[3] = {0, 0.5f, 3.5f}, fwd[3] = {0, -0.14f, -1}, up[3] = {0, 1, 0};
    gb_sb_icosphere(s, c, 1.0f, 2, m, 0, 0);
    gb_sb_camera(s, eye, fwd, up, 0.9f);
    gb_sb_finish(s);
    const float L[3] = {0.5f, 1.0f, 0.25f};
    gb_sb_environment(s, 0, 0, NULL, L, 1.0f, 0.0f);
    for (uint32_t er = 1; er <= 4; er += 3) {
        gb_film film;
        render_er(s, 16, 16, 256, 32, 2, 9, er, &film);
        double worst = 0.0;
        for (int ch = 0; ch < 3; ch++) {
            double mean, sd;
            film_channel(&film, ch, &mean, &sd);
            printf("white furnace sphere, emit rays %u: channel %d mean %.5f expect %.5f (se %.5f)\n", er, ch, mean,
                   L[ch], sd / 16.0);
            assert_true(fabs(mean - L[ch]) < 4.0 * sd / 16.0 + 1e-6);
            assert_true(fabs(mean / L[ch] - 1.0) < 0.005);
            for (int i = 0; i < 16 * 16; i++)
                worst = fmax(worst, fabs(film.sum[3 * i + ch] / film.spp / L[ch] - 1.0));
        }
        printf("white furnace sphere, emit rays %u: worst pixel %.3f%%\n", er, 100.0 * worst);
        assert_true(worst < 0.05);
        gb_film_cleanup(&film);
    }
    gb_sb_free(s);
}

/* The environment beside another light: NEE picks it half of the time (all of the time alone,
 * gb_tracer_create), and the plane under a uniform sky L with a point light of intensity I at
 * height h has radiance ρ·L + ρ/π · I·h/d³ (d the distance to the light), averaged here over
 * each pixel's footprint (4×4 sub-samples). The pick itself is noise (a sample takes either
 * light, at twice its share): the pixels' ratios to the answer spread by ~4% at 256 spp. Their
 * mean must be 1 within 4 standard errors (that spread / √256) and 1%, and no pixel further
 * than 5 spreads from it (measured: +0.40%, 1.7 standard errors; worst 2.7 spreads). */
static void test_pt_env_beside_a_point_light(void **state)
{
    (void)state;
    const float rho = 0.5f, L[3] = {0.4f, 0.4f, 0.4f}, I = 2.0f, h = 0.6f;
    gb_scene *s = gb_sb_sky_plane_scene(rho, rho, rho);
    gb_sb_environment(s, 0, 0, NULL, L, 1.0f, 0.0f);
    gb_tracer *tr = NULL;
    assert_int_equal(gb_tracer_create(s, &tr), GB_OK);
    assert_true(tr->env_pick == 1.0f);
    gb_tracer_destroy(tr);
    const float lp[3] = {0.1f, h, 0.15f};
    gb_sb_point_light(s, lp, I, I, I);
    assert_int_equal(gb_tracer_create(s, &tr), GB_OK);
    assert_true(fabsf(tr->env_pick - 0.5f) < 1e-6f);
    gb_tracer_destroy(tr);
    const int w = 16, hh = 16;
    gb_film film;
    render(s, w, hh, 256, 32, 2, 8, &film);
    gb_view view;
    gb_view_init(&view, &s->cameras[0], w, hh);
    const float *cam = s->cameras[0].origin;
    double r1 = 0.0, r2 = 0.0, worst = 0.0, ratio[16 * 16];
    for (int y = 0; y < hh; y++)
        for (int x = 0; x < w; x++) {
            double ref = 0.0;
            for (int j = 0; j < 4; j++)
                for (int i = 0; i < 4; i++) {
                    gb_vec3 d = gb_view_ray_dir(&view, x + (i + 0.5f) / 4, y + (j + 0.5f) / 4);
                    double t = -cam[1] / d.y, px = cam[0] + t * d.x, pz = cam[2] + t * d.z;
                    double dx = lp[0] - px, dz = lp[2] - pz, d2 = dx * dx + h * h + dz * dz;
                    ref += (rho * L[0] + rho / M_PI * I * h / (d2 * sqrt(d2))) / 16.0;
                }
            double q = film.sum[3 * (y * w + x)] / film.spp / ref;
            ratio[y * w + x] = q;
            r1 += q / (w * hh);
            r2 += q * q / (w * hh);
        }
    double sd = sqrt(fmax(r2 - r1 * r1, 0.0)), se = sd / sqrt((double)(w * hh));
    for (int i = 0; i < w * hh; i++)
        worst = fmax(worst, fabs(ratio[i] - 1.0) / sd);
    printf("sky beside a point light: mean ratio to the answer %.5f (se %.5f, pixel spread %.4f), worst pixel %.2f "
           "spreads away\n", r1, se, sd, worst);
    assert_true(fabs(r1 - 1.0) < 4.0 * se && fabs(r1 - 1.0) < 0.01);
    assert_true(worst < 5.0);
    gb_film_cleanup(&film);
    gb_sb_free(s);
}

/* --env-rotate on the image: camera rays only (max depth 1), the sky map seen from a camera
 * looking along +X with no rotation and from one looking along −X with 180°: the same image
 * (the second camera's rays are the first's turned by 180° about +Y, which the rotation turns
 * back). 360° is the image of 0°, and 90° another image. */
static void test_pt_env_rotate_180_mirrors_360_identity(void **state)
{
    (void)state;
    float *sky = gb_sb_sky_texels(64, 32);
    float *img[4];
    const float rot[4] = {0.0f, 180.0f, 360.0f, 90.0f};
    for (int k = 0; k < 4; k++) {
        gb_scene *s = gb_sb_new();
        uint32_t m = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
        const float q0[3] = {-50, -50, -50}, q1[3] = {-49, -50, -50}, q2[3] = {-49, -49, -50};
        gb_sb_triangle(s, q0, q1, q2, m); /* out of view: the tracer needs some geometry */
        const float eye[3] = {0, 0, 0}, fx[3] = {1, 0.2f, 0}, fmx[3] = {-1, 0.2f, 0}, up[3] = {0, 1, 0};
        gb_sb_camera(s, eye, k == 1 ? fmx : fx, up, 1.2f);
        gb_sb_finish(s);
        gb_sb_environment(s, 64, 32, sky, NULL, 1.0f, rot[k]);
        gb_film film;
        render(s, 24, 12, 4, 1, 2, 5, &film);
        img[k] = malloc(sizeof(float) * 3 * 24 * 12);
        assert_non_null(img[k]);
        gb_film_resolve(&film, img[k]);
        gb_film_cleanup(&film);
        gb_sb_free(s);
    }
    double d180 = 0.0, d360 = 0.0, d90 = 0.0, peak = 0.0;
    for (int i = 0; i < 3 * 24 * 12; i++) {
        peak = fmax(peak, img[0][i]);
        d180 = fmax(d180, fabs(img[1][i] - img[0][i]));
        d360 = fmax(d360, fabs(img[2][i] - img[0][i]));
        d90 = fmax(d90, fabs(img[3][i] - img[0][i]));
    }
    printf("rotated skies: max |difference| 180° mirrored %.3g, 360° %.3g, 90° %.3g (peak %.3g)\n", d180, d360, d90,
           peak);
    /* Float rounding of the rotated rays only (the sun's edge is the steepest texel step). */
    assert_true(d180 < 1e-4 * peak);
    assert_true(d360 < 1e-4 * peak);
    assert_true(d90 > 0.1);
    for (int k = 0; k < 4; k++)
        free(img[k]);
    free(sky);
}

int main(void)
{
    gb_log_set_level(GB_LOG_WARN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pt_pbrt_sphere_radiance_one),
        cmocka_unit_test(test_pt_furnace_rho_08),
        cmocka_unit_test(test_pt_furnace_rho_095),
        cmocka_unit_test(test_pt_direct_square_light),
        cmocka_unit_test(test_pt_deterministic_across_threads),
        cmocka_unit_test(test_pt_emit_rays_same_mean_less_noise),
        cmocka_unit_test(test_pt_env_plane_under_uniform_sky),
        cmocka_unit_test(test_pt_env_plane_under_map),
        cmocka_unit_test(test_pt_env_white_furnace_sphere),
        cmocka_unit_test(test_pt_env_beside_a_point_light),
        cmocka_unit_test(test_pt_env_rotate_180_mirrors_360_identity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
