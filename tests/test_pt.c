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
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
