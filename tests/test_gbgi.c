/* SPDX-License-Identifier: MIT */
/* The gbgi integrator against analytic answers and against pt (DESIGN §3–§7). Built twice:
 * test_gbgi runs the graph stages with the host reference (label cpu), test_gbgi_cl with
 * GB_TEST_DEVICE on the OpenCL device (label opencl: PoCL in CI), so that every property below
 * holds for both, and test_gbgi_cl also checks the device against the host reference. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/log.h"
#include "gbgi/neighbours.h"
#include "graph/gbgi.h"
#include "image/film.h"
#include "image/metrics.h"
#include "scene/environment.h"
#include "support/cl_fixture.h"
#include "support/scene_build.h"
#include "trace/render.h"
#include "trace/tracer.h"

/* Every gb_gbgi_opts of this file goes through here: host reference or device. */
static void gbgi_defaults(gb_gbgi_opts *g)
{
    gb_gbgi_opts_default(g);
#ifdef GB_TEST_DEVICE
    g->host_only = 0;
#else
    g->host_only = 1;
#endif
}

#define NEED_DEVICE(state) GB_CL_NEED_DEVICE(state)
#define NEED_DEVICE_STATISTICAL(state) GB_CL_NEED_DEVICE_STATISTICAL(state)
/* Nonzero on Oclgrind, where a gbgi render takes about 5 ms a sample with the checks of
 * tools/oclgrind-check.sh: the exact tests below render smaller there. */
#define simulated(state) gb_cl_state_simulated(state)

static void base_opts(gb_render_opts *o, int w, int h, uint32_t spp, int depth, uint64_t seed)
{
    memset(o, 0, sizeof *o);
    o->width = w;
    o->height = h;
    o->spp = spp;
    o->max_depth = depth;
    o->threads = 2;
    o->seed = seed;
    o->quiet = 1;
}

/* Renders into rgb (3 floats per pixel, caller frees) with pt or gbgi. */
static float *render(const gb_scene *s, const gb_render_opts *o, const gb_gbgi_opts *g, gb_gbgi_stats *gs_out)
{
    gb_tracer *tr = NULL;
    assert_int_equal(gb_tracer_create(s, &tr), GB_OK);
    gb_film film;
    assert_int_equal(gb_film_init(&film, o->width, o->height), GB_OK);
    gb_render_stats rs = {0};
    gb_gbgi_stats gs = {0};
    if (g)
        assert_int_equal(gb_gbgi_render(tr, o, g, &film, &rs, &gs), GB_OK);
    else
        assert_int_equal(gb_pt_render(tr, o, &film, &rs), GB_OK);
    assert_int_equal(rs.spp, o->spp);
    float *rgb = malloc(sizeof(float) * 3 * o->width * o->height);
    assert_non_null(rgb);
    gb_film_resolve(&film, rgb);
    gb_film_cleanup(&film);
    gb_tracer_destroy(tr);
    if (gs_out)
        *gs_out = gs;
    return rgb;
}

static double mean_of(const float *rgb, int n)
{
    double s = 0.0;
    for (int i = 0; i < 3 * n; i++)
        s += rgb[i];
    return s / (3.0 * n);
}

static int all_finite(const float *rgb, int n)
{
    for (int i = 0; i < 3 * n; i++)
        if (!isfinite(rgb[i]))
            return 0;
    return 1;
}

/* A gbgi render (options g, one round of o->spp) compared with ref: its metrics in *m. */
static void gbgi_metrics(const gb_scene *s, const gb_render_opts *o, gb_gbgi_opts *g, const float *ref, gb_metrics *m)
{
    g->round_spp = o->spp;
    float *img = render(s, o, g, NULL);
    assert_true(all_finite(img, o->width * o->height));
    gb_metrics_compute(img, ref, o->width, o->height, m);
    free(img);
}

/* A corrugated sheet: ridges along y of period `period` whose faces slope at +20° and −20°,
 * the whole sheet turned 22.5° about y and 10° about x (so that both faces' normals fall in one
 * normal bucket of the voxel key, DESIGN §4) and centred at `c`; 2·half wide and high. */
static void corrugated_sheet(gb_scene *s, const float *c, float half, float period, uint32_t m)
{
    const float ay = 0.3927f, ax = 0.1745f, h = 0.5f * period * tanf(0.349f);
    int n = (int)(2.0f * half / period);
    for (int i = 0; i < 2 * n; i++) {
        float x0 = -half + 0.5f * period * (float)i, x1 = x0 + 0.5f * period;
        float z0 = (i % 2) ? h : 0.0f, z1 = (i % 2) ? 0.0f : h;
        float q[4][3] = {{x0, -half, z0}, {x1, -half, z1}, {x1, half, z1}, {x0, half, z0}};
        for (int k = 0; k < 4; k++) {
            float x = q[k][0], y = q[k][1], z = q[k][2];
            float xr = cosf(ay) * x + sinf(ay) * z, zr = -sinf(ay) * x + cosf(ay) * z; /* about y */
            float yr = cosf(ax) * y - sinf(ax) * zr, zr2 = sinf(ax) * y + cosf(ax) * zr; /* about x */
            q[k][0] = c[0] + xr;
            q[k][1] = c[1] + yr;
            q[k][2] = c[2] + zr2;
        }
        gb_sb_quad(s, q[0], q[1], q[2], q[3], m);
    }
}

/* The closed furnace of albedo rho, every surface emitting 0.1 from both sides, seen from eye
 * along fwd at res², spp in one round (seed); with the corrugated sheet when sheet != 0. */
static float *furnace_image(float rho, const float *eye, const float *fwd, int res, uint32_t spp, uint64_t seed,
                            int sheet, gb_gbgi_stats *gs)
{
    gb_scene *s = gb_sb_new();
    const float up[3] = {0, 1, 0}, c[3] = {0, 0, -0.6f};
    uint32_t m = gb_sb_add_material(s, gb_sb_lambert(rho, rho, rho, 0.1f, 0.1f, 0.1f, 1));
    gb_sb_box_inward(s, 1.0f, m);
    if (sheet)
        corrugated_sheet(s, c, 0.8f, 0.05f, m);
    gb_sb_camera(s, eye, fwd, up, 1.2f);
    gb_sb_finish(s);
    gb_render_opts o;
    base_opts(&o, res, res, spp, 4000, seed);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = spp;
    float *rgb = render(s, &o, &g, gs);
    assert_true(all_finite(rgb, res * res));
    gb_sb_free(s);
    return rgb;
}

/* Closed furnace (a cube room, every wall emitting Le from both sides, albedo ρ): the radiance
 * everywhere is Le/(1 − ρ). The graph must neither leak nor double-count: D carries the emission
 * once, W·L the reflections, and Σ_e W[e] estimates ρ. max_depth 4000 lets the transfer run to
 * its early stop (a slice below 1e-6 of the sum: ρ^n < 1e-6 at n ≈ 1400 for ρ = 0.99). Flat
 * walls, so every voxel holds one normal (test_gbgi_furnace_corrugated has voxels of two).
 * Tolerance: 3 seeds of pt at the same spp spread by ~1% (ρ = 0.9) and ~2.5% (ρ = 0.99);
 * the bounds are 2% and 5%. */
static void gbgi_furnace(float rho, double tol)
{
    const float c[3] = {0, 0, 0}, fwd[3] = {0.3f, 0.2f, -1};
    gb_gbgi_stats gs;
    float *rgb = furnace_image(rho, c, fwd, 16, 16, 11, 0, &gs);
    double mean = mean_of(rgb, 16 * 16), expect = 0.1 / (1.0 - rho);
    printf("gbgi furnace rho=%.2f: mean %.4f expect %.4f (%u slices, %llu voxels, %llu records)\n", rho, mean, expect,
           gs.slices, (unsigned long long)gs.voxels, (unsigned long long)gs.records);
    assert_true(fabs(mean / expect - 1.0) < tol);
    free(rgb);
}

static void test_gbgi_furnace_rho_09(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gbgi_furnace(0.9f, 0.02);
}

static void test_gbgi_furnace_rho_099(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gbgi_furnace(0.99f, 0.05);
}

/* The closed furnace with a corrugated sheet (faces 40° apart, a period of a third of a voxel)
 * filling the middle of the view: the radiance is still Le/(1 − ρ) everywhere, on both faces.
 * Each voxel on the sheet holds records of both faces, so this tests the coverage of light
 * samples, the records' own frames in the transfer and the turned, separately clamped indirect
 * vectors (gbgi/cover.h, gbgi/irradiance.h). Measured: 1.008; 0.852 with the plain average of irradiance
 * vectors over differently facing records (commit c688b13), 0.904 with the coverage, own
 * frames and turned but world-direction indirect vectors. pt: 0.9996. Mean over the central
 * 12×12 pixels (all on the sheet), 32 spp at 32²; the same tolerance as the furnace at
 * ρ = 0.9 (2%). */
static void test_gbgi_furnace_corrugated(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    const float eye[3] = {0, 0, 0.9f}, fwd[3] = {0, 0, -1};
    float *rgb = furnace_image(0.9f, eye, fwd, 32, 32, 5, 1, NULL);
    double sum = 0.0;
    for (int y = 10; y < 22; y++)
        for (int x = 10; x < 22; x++)
            for (int k = 0; k < 3; k++)
                sum += rgb[3 * (32 * y + x) + k];
    double mean = sum / (3.0 * 144), expect = 0.1 / (1.0 - 0.9);
    printf("gbgi furnace, corrugated sheet: mean %.4f expect %.4f\n", mean, expect);
    assert_true(fabs(mean / expect - 1.0) < 0.02);
    free(rgb);
}

static gb_scene *cornell(void)
{
    gb_scene *s = NULL;
    assert_int_equal(gb_scene_cornell(&s), GB_OK);
    return s;
}

/* The ring around a voxel's 3×3×3 neighbourhood (gb_gbgi_ring_weight) where the light is
 * smooth: a grey ground (albedo 0.5) under a uniform emissive dome (radiance 1, black base), so
 * every ground pixel is exactly 0.5 (nothing else bounces: the ground sees only the dome) and
 * the dome's light samples are wide ones, averaged with the bounce light. With the ring, the
 * same records give a lower error against the exact image and the same mean (no bias where
 * nothing varies). Measured at 32×32, 8 spp, two seeds: relMSE 3.2e-3 with the ring against
 * 6.3e-3 without (0.51), means 0.5002 and 0.4998. */
static void test_gbgi_ring_lowers_error_under_sky(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = gb_sb_new();
    uint32_t ground = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    uint32_t sky = gb_sb_add_material(s, gb_sb_lambert(0, 0, 0, 1.0f, 1.0f, 1.0f, 0));
    const float g0[3] = {-20, 0, -20}, g1[3] = {-20, 0, 20}, g2[3] = {20, 0, 20}, g3[3] = {20, 0, -20};
    gb_sb_quad(s, g0, g1, g2, g3, ground);
    const float c[3] = {0, 0, 0}, eye[3] = {0, 2, 6}, fwd[3] = {0, -0.7071068f, -0.7071068f}, up[3] = {0, 1, 0};
    gb_sb_icosphere(s, c, 30.0f, 3, sky, 1, 0);
    gb_sb_camera(s, eye, fwd, up, 0.6f);
    gb_sb_finish(s);
    const int w = 32, h = 32;
    float *exact = malloc(sizeof(float) * 3 * w * h);
    assert_non_null(exact);
    for (int i = 0; i < 3 * w * h; i++)
        exact[i] = 0.5f;
    double err[2] = {0.0, 0.0}, mean[2] = {0.0, 0.0};
    for (uint64_t seed = 1; seed <= 2; seed++)
        for (int no_ring = 0; no_ring < 2; no_ring++) {
            gb_render_opts o;
            base_opts(&o, w, h, 8, 32, seed);
            gb_gbgi_opts g;
            gbgi_defaults(&g);
            g.no_ring = no_ring;
            gb_metrics m;
            gbgi_metrics(s, &o, &g, exact, &m);
            err[no_ring] += m.relmse;
            mean[no_ring] += 0.5 * m.mean_a;
        }
    printf("ground under a sky, 8 spp, two seeds: relMSE %.3g with the ring, %.3g without (%.2f); means %.4f %.4f "
           "(exact 0.5)\n", err[0], err[1], err[0] / err[1], mean[0], mean[1]);
    assert_true(err[0] < 0.7 * err[1]);
    assert_true(fabs(mean[0] / 0.5 - 1.0) < 0.01);
    free(exact);
    gb_sb_free(s);
}

/* Lambertian Cornell box at 32×32: gbgi at 64 spp against pt at 64 spp, both against a
 * 1024-spp pt reference, summed over six seeds. "Well below" here means gbgi's relMSE is under
 * 0.4 of pt's (measured 0.28 since the ring of commit 78508dc, which spans a third of the box at
 * this size; 0.24 before it; 0.27 after the emission rays and neighbourhood average of the
 * indirect light of commits 7090b51 and eaab3a0, 0.41 before them, when the bound was a half).
 * One seed is not enough: at low spp a single bright path that a voxel
 * shares moves gbgi's relMSE by 3× from seed to seed. */
static void test_gbgi_cornell_beats_pt_at_equal_spp(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell();
    const int w = 32, h = 32, seeds = 6;
    gb_render_opts o;
    base_opts(&o, w, h, 1024, 32, 100);
    float *ref = render(s, &o, NULL, NULL);
    double sum_pt = 0.0, sum_gi = 0.0;
    for (int k = 0; k < seeds; k++) {
        base_opts(&o, w, h, 64, 32, (uint64_t)(1 + k));
        float *pt = render(s, &o, NULL, NULL);
        gb_gbgi_opts g;
        gbgi_defaults(&g);
        g.round_spp = 64;
        float *gi = render(s, &o, &g, NULL);
        gb_metrics mp, mg;
        gb_metrics_compute(pt, ref, w, h, &mp);
        gb_metrics_compute(gi, ref, w, h, &mg);
        printf("cornell 64 spp, seed %d: relMSE pt %.5f gbgi %.5f; means pt %.4f gbgi %.4f ref %.4f\n", 1 + k,
               mp.relmse, mg.relmse, mp.mean_a, mg.mean_a, mp.mean_b);
        assert_true(all_finite(gi, w * h));
        sum_pt += mp.relmse;
        sum_gi += mg.relmse;
        free(pt);
        free(gi);
    }
    printf("cornell 64 spp: relMSE summed over %d seeds pt %.5f gbgi %.5f (ratio %.2f)\n", seeds, sum_pt, sum_gi,
           sum_gi / sum_pt);
    assert_true(sum_gi < 0.4 * sum_pt);
    free(ref);
    gb_scene_free(s);
}

/* The Cornell box with a tall block of default glTF plastic (roughness 0.5, specular 1: F0 0.04
 * over a diffuse base): mostly diffuse, so its pixels take the split gather (irradiance vector
 * for the diffuse lobe, a few samples for the glossy one). */
static gb_scene *cornell_plastic(void)
{
    gb_scene *s = cornell();
    gb_material plastic = gb_sb_lambert(0.6f, 0.6f, 0.55f, 0, 0, 0, 0);
    plastic.roughness = 0.5f;
    plastic.specular = 1.0f;
    uint32_t mp = gb_sb_add_material(s, plastic);
    for (uint32_t t = 20; t < 30; t++)
        s->tri_material[t] = mp;
    gb_sb_finish(s);
    return s;
}

/* The split gather against the sample-by-sample one (--exact-gather, every pixel over M of its
 * voxel's samples with the full BSDF): the same estimate but for the coupling g(μ) taken at the
 * voxel's normal, so the image means agree; measured 0.04% apart on this scene, bound 2%. */
static void test_gbgi_split_gather_matches_exact(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell_plastic();
    const int w = 32, h = 32;
    gb_render_opts o;
    base_opts(&o, w, h, 64, 32, 5);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = 64;
    float *split = render(s, &o, &g, NULL);
    g.exact_gather = 1;
    float *exact = render(s, &o, &g, NULL);
    double ms = mean_of(split, w * h), me = mean_of(exact, w * h);
    printf("plastic cornell 64 spp: mean split %.4f exact %.4f (ratio %.4f)\n", ms, me, ms / me);
    assert_true(all_finite(split, w * h));
    assert_true(fabs(ms / me - 1.0) < 0.02);
    free(split);
    free(exact);
    gb_scene_free(s);
}

/* Camera-only samples (--aa): at the same 4 paths per pixel, 4 camera samples per path gather
 * the same voxels from 4× as many pixel positions, so the pixel-coverage noise (the light's
 * edge, the blocks' silhouettes) falls and nothing else moves: relMSE against the 4096-spp
 * reference must drop, the mean stay within 3% of aa = 1's. Summed over four seeds, as one
 * 32×32 image's relMSE varies by 4× from seed to seed (measured: aa 1 0.024–0.107, aa 4
 * 0.014–0.031; RMSE 0.13–0.16 against 0.04–0.09). */
static void test_gbgi_camera_samples_lower_error(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell();
    const int w = 32, h = 32;
    gb_render_opts o;
    base_opts(&o, w, h, 4096, 32, 100);
    float *ref = render(s, &o, NULL, NULL);
    double rel1 = 0.0, rel4 = 0.0, mean1 = 0.0, mean4 = 0.0;
    for (uint64_t seed = 1; seed <= 4; seed++) {
        base_opts(&o, w, h, 4, 32, seed);
        gb_gbgi_opts g;
        gbgi_defaults(&g);
        g.round_spp = 4;
        float *a1 = render(s, &o, &g, NULL);
        g.aa = 4;
        float *a4 = render(s, &o, &g, NULL);
        gb_metrics m1, m4;
        gb_metrics_compute(a1, ref, w, h, &m1);
        gb_metrics_compute(a4, ref, w, h, &m4);
        printf("cornell 4 spp, seed %llu: relMSE aa 1 %.5f, aa 4 %.5f; means %.4f %.4f ref %.4f\n",
               (unsigned long long)seed, m1.relmse, m4.relmse, m1.mean_a, m4.mean_a, m1.mean_b);
        assert_true(all_finite(a4, w * h));
        rel1 += m1.relmse;
        rel4 += m4.relmse;
        mean1 += m1.mean_a;
        mean4 += m4.mean_a;
        free(a1);
        free(a4);
    }
    assert_true(rel4 < 0.8 * rel1);
    assert_true(fabs(mean4 / mean1 - 1.0) < 0.03);
    free(ref);
    gb_scene_free(s);
}

/* Consistency: with tiny voxels (0.05 px, almost one record per voxel) gbgi's estimator is the
 * path's own, so its image mean matches pt's within noise. At 1024 spp and 16×16 three pt seeds
 * spread by 1.1% (the light's bright pixels dominate); the bound is 2%. */
static void test_gbgi_tiny_voxels_match_pt_mean(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell();
    gb_render_opts o;
    base_opts(&o, 16, 16, 1024, 32, 3);
    float *pt = render(s, &o, NULL, NULL);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.voxel_px = 0.05f;
    g.round_spp = 256;
    float *gi = render(s, &o, &g, NULL);
    double mp = mean_of(pt, 256), mg = mean_of(gi, 256);
    printf("tiny voxels: mean pt %.5f gbgi %.5f\n", mp, mg);
    assert_true(fabs(mg / mp - 1.0) < 0.02);
    free(pt);
    free(gi);
    gb_scene_free(s);
}

/* Determinism: same options, 1 or 2 threads, bit-identical images. */
static void test_gbgi_deterministic_across_threads(void **state)
{
    NEED_DEVICE(state);
    gb_scene *s = cornell();
    const int w = simulated(state) ? 8 : 24, h = simulated(state) ? 6 : 17; /* smaller on Oclgrind */
    gb_render_opts o;
    base_opts(&o, w, h, 4, 32, 9);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = 2;
    o.threads = 1;
    float *a = render(s, &o, &g, NULL);
    o.threads = 2;
    float *b = render(s, &o, &g, NULL);
    assert_memory_equal(a, b, sizeof(float) * 3 * w * h);
    free(a);
    free(b);
    gb_scene_free(s);
}


/* The Cornell box with a mirror tall block, a glossy metal floor (roughness 0.4) and a glass
 * sphere (KHR_materials_volume, ior 1.5) on the short block: specular chains collapse into
 * segments, near-specular vertices continue the chain. */
static gb_scene *cornell_specular(void)
{
    gb_scene *s = cornell();
    gb_material mirror = gb_sb_lambert(0.9f, 0.9f, 0.9f, 0, 0, 0, 0);
    mirror.metallic = 1.0f;
    mirror.roughness = 0.0f;
    mirror.specular = 1.0f;
    gb_material glossy = gb_sb_lambert(0.8f, 0.7f, 0.5f, 0, 0, 0, 0);
    glossy.metallic = 1.0f;
    glossy.roughness = 0.4f;
    glossy.specular = 1.0f;
    gb_material glass = gb_sb_lambert(1, 1, 1, 0, 0, 0, 0);
    glass.transmission = 1.0f;
    glass.roughness = 0.0f;
    glass.specular = 1.0f;
    glass.flags = GB_MAT_VOLUME;
    uint32_t mm = gb_sb_add_material(s, mirror), mg = gb_sb_add_material(s, glossy), mt = gb_sb_add_material(s, glass);
    /* Triangles 0-1 are the floor, 20-29 the tall block (cornell.c's quad order). */
    s->tri_material[0] = s->tri_material[1] = mg;
    for (uint32_t t = 20; t < 30; t++)
        s->tri_material[t] = mm;
    const float c[3] = {0.186f, 0.236f, 0.169f};
    gb_sb_icosphere(s, c, 0.07f, 3, mt, 0, 1);
    gb_sb_finish(s);
    return s;
}

static double max_of(const float *rgb, int n)
{
    double m = 0.0;
    for (int i = 0; i < 3 * n; i++)
        m = rgb[i] > m ? rgb[i] : m;
    return m;
}

/* Mirror, glass and glossy render without NaN/Inf and close to pt: at 64 spp the image mean
 * within 5% of a 1024-spp pt reference (measured: gbgi +0.5%; pt's own 64-spp mean is 6% low
 * there, the glass caustics being heavy-tailed) and relMSE below pt's at the same spp. */
#ifndef GB_SPEC_SPP
#define GB_SPEC_SPP 64
#endif
static void test_gbgi_specular_scene_close_to_pt(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell_specular();
    const int w = 24, h = 24;
    gb_render_opts o;
    base_opts(&o, w, h, 1024, 32, 200);
    float *ref = render(s, &o, NULL, NULL);
    base_opts(&o, w, h, GB_SPEC_SPP, 32, 4);
    float *pt = render(s, &o, NULL, NULL);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = GB_SPEC_SPP;
    float *gi = render(s, &o, &g, NULL);
    gb_metrics mp, mg;
    gb_metrics_compute(pt, ref, w, h, &mp);
    gb_metrics_compute(gi, ref, w, h, &mg);
    printf("specular cornell %d spp: relMSE pt %.5f gbgi %.5f; means pt %.4f gbgi %.4f ref %.4f\n", GB_SPEC_SPP,
           mp.relmse, mg.relmse, mp.mean_a, mg.mean_a, mp.mean_b);
    assert_true(all_finite(gi, w * h));
    assert_true(fabs(mg.mean_a / mg.mean_b - 1.0) < 0.05);
    assert_true(mg.relmse < mp.relmse);
    free(ref);
    free(pt);
    free(gi);
    gb_scene_free(s);
}

/* The Cornell box with floor and three walls of rough metal (roughness 0.45, GGX α 0.2; the
 * ceiling and blocks white): gbgi's relMSE at equal spp below pt's (64 spp, against a 1024-spp
 * pt reference, summed over two seeds). Mostly glossy vertices continue the chain (measured:
 * 0.29 of pt's, host and device); voxelised (--glossy-voxels, as before commit e44f9ee), sharing
 * samples across ω_o through the gather made fireflies: 4.6× pt's. */
static void test_gbgi_metal_room_below_pt(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell();
    gb_material metal = gb_sb_lambert(0.9f, 0.8f, 0.6f, 0, 0, 0, 0);
    metal.metallic = 1.0f;
    metal.roughness = 0.45f;
    metal.specular = 1.0f;
    uint32_t mm = gb_sb_add_material(s, metal);
    const uint32_t tris[] = {0, 1, 4, 5, 6, 7, 8, 9}; /* floor, back, left, right (cornell.c) */
    for (size_t i = 0; i < sizeof tris / sizeof tris[0]; i++)
        s->tri_material[tris[i]] = mm;
    gb_sb_finish(s);
    const int w = 24, h = 24;
    gb_render_opts o;
    base_opts(&o, w, h, 1024, 32, 300);
    float *ref = render(s, &o, NULL, NULL);
    double ept = 0.0, egi[2] = {0.0, 0.0};
    for (uint64_t seed = 1; seed <= 2; seed++) {
        base_opts(&o, w, h, 64, 32, seed);
        float *pt = render(s, &o, NULL, NULL);
        gb_metrics m;
        gb_metrics_compute(pt, ref, w, h, &m);
        ept += m.relmse;
        free(pt);
        for (int voxelised = 0; voxelised < 2; voxelised++) {
            gb_gbgi_opts g;
            gbgi_defaults(&g);
            g.glossy_voxels = voxelised;
            gbgi_metrics(s, &o, &g, ref, &m);
            egi[voxelised] += m.relmse;
        }
    }
    printf("metal room 64 spp, two seeds: relMSE pt %.4f, gbgi %.4f (%.2f of pt), voxelised %.4f (%.2f)\n", ept,
           egi[0], egi[0] / ept, egi[1], egi[1] / ept);
    assert_true(egi[0] < ept);
    free(ref);
    gb_scene_free(s);
}

/* A budget that forces ≥ 4 rounds gives the same image statistics as one round, and the
 * round's accounted peak stays under the budget. Over six seeds: the image mean of one 24×24
 * render at 16 spp varies by ±4% and its relMSE by 5× from seed to seed (pixel coverage of the
 * light: one sample that sees the light from a dark ceiling pixel at its edge adds ~0.05 to the
 * relMSE on its own, whatever the round size). So the means must agree within three standard
 * errors of their difference (estimated from the seeds) and within 5%, and the summed relMSE
 * within a factor 2 (smaller rounds share fewer samples). */
static void test_gbgi_rounds_within_budget(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell();
    const int w = 24, h = 24;
    gb_render_opts o;
    base_opts(&o, w, h, 512, 32, 300);
    float *ref = render(s, &o, NULL, NULL);
    enum { SEEDS = 6 };
    double rel_one = 0.0, rel_many = 0.0, m1[SEEDS], mm[SEEDS];
    for (int k = 0; k < SEEDS; k++) {
        uint64_t seed = 8 + (uint64_t)k;
        base_opts(&o, w, h, 16, 32, seed);
        gb_gbgi_opts g;
        gbgi_defaults(&g);
        g.round_spp = 16;
        gb_gbgi_stats one, many;
        float *a = render(s, &o, &g, &one);
        g.round_spp = 0;
#ifdef GB_TEST_DEVICE
        g.mem_budget = 3000000; /* ~4 spp of this 24×24 Cornell box per round on the device */
#else
        g.mem_budget = 1200000; /* ~4 spp per round with the host reference */
#endif
        float *b = render(s, &o, &g, &many);
        gb_metrics ma, mb;
        gb_metrics_compute(a, ref, w, h, &ma);
        gb_metrics_compute(b, ref, w, h, &mb);
        printf("rounds, seed %llu: 1 round relMSE %.5f mean %.4f; %u rounds relMSE %.5f mean %.4f; peak host %llu, "
               "device %llu of %llu bytes\n",
               (unsigned long long)seed, ma.relmse, ma.mean_a, many.rounds, mb.relmse, mb.mean_a,
               (unsigned long long)many.peak_host_bytes, (unsigned long long)many.peak_device_bytes,
               (unsigned long long)g.mem_budget);
        assert_int_equal(one.rounds, 1);
        assert_true(many.rounds >= 4);
        assert_true(many.peak_host_bytes <= g.mem_budget);
        assert_true(many.peak_device_bytes <= g.mem_budget);
        rel_one += ma.relmse;
        rel_many += mb.relmse;
        m1[k] = ma.mean_a;
        mm[k] = mb.mean_a;
        free(a);
        free(b);
    }
    double a1 = 0.0, am = 0.0, v1 = 0.0, vm = 0.0;
    for (int k = 0; k < SEEDS; k++) {
        a1 += m1[k] / SEEDS;
        am += mm[k] / SEEDS;
    }
    for (int k = 0; k < SEEDS; k++) {
        v1 += (m1[k] - a1) * (m1[k] - a1) / (SEEDS - 1);
        vm += (mm[k] - am) * (mm[k] - am) / (SEEDS - 1);
    }
    double se = sqrt((v1 + vm) / SEEDS);
    printf("rounds: means %.4f (1 round) %.4f (many), standard error of the difference %.4f; relMSE sums %.4f %.4f\n",
           a1, am, se, rel_one, rel_many);
    assert_true(fabs(am - a1) < 3.0 * se);
    assert_true(fabs(am / a1 - 1.0) < 0.05);
    assert_true(rel_many < 2.0 * rel_one && rel_one < 2.0 * rel_many);
    free(ref);
    gb_scene_free(s);
}

#ifndef GB_TEST_DEVICE
/* The ring table (gb_gbgi_ring_cell) holds the 98 offsets at Chebyshev distance 2, each once,
 * in the order of the 5×5×5 block (dx fastest), the order the ring's sums are taken in. */
static void test_gbgi_ring_table(void **state)
{
    (void)state;
    int i = 0;
    for (int c = 0; c < 125; c++) {
        int dx = c % 5 - 2, dy = (c / 5) % 5 - 2, dz = c / 25 - 2;
        if (abs(dx) < 2 && abs(dy) < 2 && abs(dz) < 2)
            continue;
        assert_true(i < GB_GBGI_RING_CELLS);
        int tx, ty, tz;
        gb_gbgi_ring_cell(i++, &tx, &ty, &tz);
        assert_int_equal(tx, dx);
        assert_int_equal(ty, dy);
        assert_int_equal(tz, dz);
    }
    assert_int_equal(i, GB_GBGI_RING_CELLS);
}

/* Round sizes (gb_gbgi_round_spp): what the budget holds, at most a 1 GiB working set unless
 * that is under 16 spp, the rounds left split evenly. */
static void test_gbgi_round_sizes(void **state)
{
    (void)state;
    const double gib = 1073741824.0;
    const uint64_t big = 64ull << 30;
    /* The working set decides: 20 spp fit in 1 GiB, so 64 spp go as 4 rounds of 16. */
    assert_int_equal(gb_gbgi_round_spp(64, gib / 20.0, big, 0, 1), 16);
    /* Without the even split: the 20 that fit. */
    assert_int_equal(gb_gbgi_round_spp(64, gib / 20.0, big, 0, 0), 20);
    /* 63 spp left at 32 per GiB: two rounds, 32 and then 31. */
    assert_int_equal(gb_gbgi_round_spp(63, gib / 32.0, big, 0, 1), 32);
    assert_int_equal(gb_gbgi_round_spp(31, gib / 32.0, big, 0, 1), 31);
    /* Everything fits in one round. */
    assert_int_equal(gb_gbgi_round_spp(64, gib / 100.0, big, 0, 1), 64);
    /* Only 4 spp fit in 1 GiB: rounds stay at 16, since the budget holds them. */
    assert_int_equal(gb_gbgi_round_spp(64, gib / 4.0, big, 0, 1), 16);
    /* ... unless the budget does not: 2 GiB holds 8. */
    assert_int_equal(gb_gbgi_round_spp(64, gib / 4.0, 2ull << 30, 0, 1), 8);
    /* After a device OOM at 8 spp the round is at most the 4 known to fit. */
    assert_int_equal(gb_gbgi_round_spp(64, gib / 4.0, big, 4, 1), 4);
    /* A sample larger than the budget still makes progress; nothing left, nothing to do. */
    assert_int_equal(gb_gbgi_round_spp(64, 4.0 * gib, 1ull << 30, 0, 1), 1);
    assert_int_equal(gb_gbgi_round_spp(0, gib, big, 0, 1), 0);
}

/* The ring test's threshold: the full GB_GBGI_RING_Z2 while a round holds the whole render or
 * the render is still within its first 64 spp; then the round's share of the samples so far
 * (a round of 64 that brings the render to 256 spp tests at a quarter of it), and a round
 * smaller than 64 counts as 64. */
static void test_gbgi_ring_threshold(void **state)
{
    (void)state;
    assert_true(gb_gbgi_ring_z2(1024, 1024) == GB_GBGI_RING_Z2);
    assert_true(gb_gbgi_ring_z2(1, 1) == GB_GBGI_RING_Z2);
    assert_true(gb_gbgi_ring_z2(16, 48) == GB_GBGI_RING_Z2);
    assert_true(gb_gbgi_ring_z2(63, 64) == GB_GBGI_RING_Z2);
    assert_true(gb_gbgi_ring_z2(64, 256) == 0.25f * GB_GBGI_RING_Z2);
    assert_true(gb_gbgi_ring_z2(16, 256) == 0.25f * GB_GBGI_RING_Z2);
    assert_true(gb_gbgi_ring_z2(128, 512) == 0.25f * GB_GBGI_RING_Z2);
    assert_true(gb_gbgi_ring_z2(68, 1024) < gb_gbgi_ring_z2(68, 512));
}

/* The default voxel scale: 4 px at 1 spp, falling as spp^(-1/6) to 2 px at 64 spp, 2 px beyond. */
static void test_gbgi_auto_voxel_scale(void **state)
{
    (void)state;
    assert_float_equal(gb_gbgi_auto_voxel_px(1), 4.0f, 1e-5f);
    assert_float_equal(gb_gbgi_auto_voxel_px(0), 4.0f, 1e-5f);
    assert_float_equal(gb_gbgi_auto_voxel_px(64), 2.0f, 0.0f);
    assert_float_equal(gb_gbgi_auto_voxel_px(4096), 2.0f, 0.0f);
    assert_float_equal(gb_gbgi_auto_voxel_px(8), 2.0f * sqrtf(2.0f), 1e-5f);
    for (uint64_t n = 1; n < 64; n++)
        assert_true(gb_gbgi_auto_voxel_px(n + 1) < gb_gbgi_auto_voxel_px(n));
}
#endif

/* The default voxel scale is gb_gbgi_auto_voxel_px of the render's spp: a default 1-spp render
 * is the --voxel-px 4 one byte for byte and has fewer voxels than --voxel-px 2; from 64 spp on
 * the default is the --voxel-px 2 render. */
static void test_gbgi_default_voxel_scale_applied(void **state)
{
    NEED_DEVICE(state);
    if (simulated(state)) {
        print_message("skipped on Oclgrind: the voxel scales differ only from 96^2 on and the second rule "
                      "needs 64 spp (40000 samples, minutes there); its kernels are checked by the other exact "
                      "tests\n");
        skip();
    }
    gb_scene *s = cornell();
    const int w = 96, h = 96; /* at 32² 2 px is already the largest level (a 32nd of the scene) */
    gb_render_opts o;
    gb_gbgi_opts g;
    gb_gbgi_stats sa, sb, sc;
    base_opts(&o, w, h, 1, 8, 5);
    gbgi_defaults(&g);
    float *a = render(s, &o, &g, &sa);
    g.voxel_px = 4.0f;
    float *b = render(s, &o, &g, &sb);
    g.voxel_px = 2.0f;
    float *c = render(s, &o, &g, &sc);
    assert_memory_equal(a, b, sizeof(float) * 3 * w * h);
    assert_int_equal(sa.voxels, sb.voxels);
    assert_true(sa.voxels < sc.voxels);
    free(a);
    free(b);
    free(c);
    base_opts(&o, 16, 16, 64, 8, 5);
    gbgi_defaults(&g);
    a = render(s, &o, &g, NULL);
    g.voxel_px = 2.0f;
    b = render(s, &o, &g, NULL);
    assert_memory_equal(a, b, sizeof(float) * 3 * 16 * 16);
    free(a);
    free(b);
    gb_scene_free(s);
}

/* A render stopped after round 2 and resumed from its checkpoint equals the uninterrupted one,
 * byte for byte. */
static void test_gbgi_resume_equals_uninterrupted(void **state)
{
    NEED_DEVICE(state);
    gb_scene *s = cornell();
    char ckpt[] = "/tmp/gbgi_test_ckpt_XXXXXX";
    int fd = mkstemp(ckpt);
    assert_true(fd >= 0);
    close(fd);
    const int w = simulated(state) ? 8 : 20, h = simulated(state) ? 6 : 14; /* smaller on Oclgrind */
    gb_render_opts o;
    base_opts(&o, w, h, 8, 32, 21);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = 2;
    g.progressive = 1;
    float *full = render(s, &o, &g, NULL);
    o.spp = 4; /* stop after two rounds */
    g.checkpoint = ckpt;
    float *part = render(s, &o, &g, NULL);
    o.spp = 8;
    g.resume = 1;
    gb_gbgi_stats gs;
    float *resumed = render(s, &o, &g, &gs);
    assert_int_equal(gs.rounds, 4);
    assert_memory_equal(full, resumed, sizeof(float) * 3 * w * h);
    remove(ckpt);
    free(full);
    free(part);
    free(resumed);
    gb_scene_free(s);
}

/* Hard cases, for both integrators: a tiny (1 mm²) very bright light (1e5 × the Cornell
 * light's radiance), albedo 0.99 walls, a grazing camera along the floor, and degenerate
 * (zero-area) triangles. No NaN/Inf may reach the film, and no pixel may exceed what the scene
 * can produce: L ≤ Le_max / (1 − ρ_max) in a closed room (×1.5 for gbgi's voxel bias). */
static void test_gbgi_hard_cases(void **state)
{
    NEED_DEVICE(state);
    gb_scene *s = cornell();
    for (uint32_t m = 0; m < s->num_materials; m++)
        if (s->materials[m].emissive[0] == 0.0f)
            for (int k = 0; k < 3; k++)
                s->materials[m].base_color[k] = 0.99f;
    gb_material tiny = gb_sb_lambert(0, 0, 0, 1.7e6f, 1.2e6f, 0.4e6f, 0);
    uint32_t mt = gb_sb_add_material(s, tiny);
    const float l0[3] = {0.278f, 0.5f, 0.28f}, l1[3] = {0.279f, 0.5f, 0.28f}, l2[3] = {0.279f, 0.5f, 0.281f};
    gb_sb_triangle(s, l0, l2, l1, mt);
    const float d0[3] = {0.1f, 0.2f, 0.3f};
    gb_sb_triangle(s, d0, d0, d0, 0);
    const float d1[3] = {0.2f, 0.2f, 0.3f}, d2[3] = {0.3f, 0.2f, 0.3f};
    gb_sb_triangle(s, d0, d1, d2, 0);
    /* Grazing: the camera just above the floor, looking along it. */
    const float cam[3] = {0.278f, 0.002f, 0.01f}, fwd[3] = {0, 0.02f, 1}, up[3] = {0, 1, 0};
    gb_sb_camera(s, cam, fwd, up, 0.8f);
    gb_sb_finish(s);
    double le_max = 1.7e6, bound = le_max / (1.0 - 0.99);
    const int res = simulated(state) ? 8 : 16, npx = res * res; /* smaller on Oclgrind */
    for (int cam_i = 0; cam_i < 2; cam_i++) {
        gb_render_opts o;
        base_opts(&o, res, res, simulated(state) ? 2 : 8, 64, 5);
        o.camera = cam_i;
        float *pt = render(s, &o, NULL, NULL);
        gb_gbgi_opts g;
        gbgi_defaults(&g);
        g.round_spp = o.spp;
        float *gi = render(s, &o, &g, NULL);
        printf("hard case camera %d: max pixel pt %.4g gbgi %.4g (bound %.4g)\n", cam_i, max_of(pt, npx),
               max_of(gi, npx), bound);
        assert_true(all_finite(pt, npx));
        assert_true(all_finite(gi, npx));
        assert_true(max_of(pt, npx) <= bound);
        assert_true(max_of(gi, npx) <= 1.5 * bound);
        free(pt);
        free(gi);
    }
    gb_scene_free(s);
}

/* Moves and scales a scene: p → p·scale + offset (cameras and bounds too). */
static void transform_scene(gb_scene *s, float scale, float offset)
{
    for (uint32_t i = 0; i < 3 * s->num_vertices; i++)
        s->positions[i] = s->positions[i] * scale + offset;
    for (uint32_t c = 0; c < s->num_cameras; c++)
        for (int k = 0; k < 3; k++)
            s->cameras[c].origin[k] = s->cameras[c].origin[k] * scale + offset;
    for (int k = 0; k < 3; k++) {
        s->bounds_min[k] = s->bounds_min[k] * scale + offset;
        s->bounds_max[k] = s->bounds_max[k] * scale + offset;
    }
}

/* Scenes far from the origin and tiny triangles (issue 6): the Cornell box scaled to a 55 m
 * room (radiance does not change with scale) renders the same at the origin and moved by 1e5
 * units, where the float grid is 8 mm: the walls move by up to 4 mm of 55 m and the light stays
 * 10 mm below the ceiling, so the mean must agree within 3% (noise ~1%); self-intersection
 * speckles from too small ray offsets would darken it far more. (The unscaled 0.55 m box cannot
 * be moved there: its light, 0.1 mm below the ceiling, would land on it.) Triangles of 1e-6
 * area (a tiny bright light) give no NaN or Inf in either integrator. */
static void test_gbgi_far_offset_and_tiny_triangles(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *a = cornell(), *b = cornell();
    transform_scene(a, 100.0f, 0.0f);
    transform_scene(b, 100.0f, 1e5f);
    /* What `gbgi render` does before building the BVH. */
    float origin[3];
    memcpy(origin, b->cameras[0].origin, sizeof origin);
    gb_scene_recenter(b, origin);
    gb_material tiny = gb_sb_lambert(0.5f, 0.5f, 0.5f, 50.0f, 50.0f, 50.0f, 1);
    uint32_t mt = gb_sb_add_material(a, tiny);
    const float t0[3] = {20.0f, 30.0f, 30.0f}, t1[3] = {20.0014f, 30.0f, 30.0f}, t2[3] = {20.0f, 30.0014f, 30.0f};
    gb_sb_triangle(a, t0, t1, t2, mt);
    gb_render_opts o;
    base_opts(&o, 24, 24, 64, 32, 31);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = 64;
    for (int mode = 0; mode < 2; mode++) {
        float *ia = render(a, &o, mode ? &g : NULL, NULL);
        float *ib = render(b, &o, mode ? &g : NULL, NULL);
        double ma = mean_of(ia, 24 * 24), mb = mean_of(ib, 24 * 24);
        printf("%s: mean at the origin %.5f, at 1e5 %.5f\n", mode ? "gbgi" : "pt", ma, mb);
        assert_true(all_finite(ia, 24 * 24));
        assert_true(all_finite(ib, 24 * 24));
        assert_true(fabs(mb / ma - 1.0) < 0.03);
        free(ia);
        free(ib);
    }
    gb_scene_free(a);
    gb_scene_free(b);
}

/* Scale: radiance does not depend on a scene's units, so the Cornell box modelled in units
 * 1024× smaller (a 0.5 mm room) or larger (a 560 m one) renders the same image, pt and gbgi,
 * seed for seed (power-of-two scales keep every float product exact; measured relMSE 0 and
 * ~1e-8). Before ray offsets followed the scene's size and shadow rays ended off the light's
 * own surface, the small box lost 13% of its light: its shadow rays, leaving their surface
 * 1/65536 off it, hit the light's own triangle before their end. Also the box 64 units from
 * the origin, left there (a lamp near a surface far from the origin, where 256-ulp offsets
 * exceed the shadow ray's relative margin): its mean within 3% (noise ~1%). */
static void test_gbgi_any_scale_same_image(void **state)
{
    NEED_DEVICE(state);
    /* On Oclgrind gbgi only (pt does not use the device) and the exact scalings only (the moved
     * box agrees within noise), at 8×8 and 2 spp. */
    const int sim = simulated(state), res = sim ? 8 : 24, npx = res * res;
    gb_render_opts o;
    base_opts(&o, res, res, sim ? 2 : 16, 32, 7);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = o.spp;
    for (int mode = sim; mode < 2; mode++) {
        gb_scene *a = cornell();
        float *ia = render(a, &o, mode ? &g : NULL, NULL);
        const float scales[2] = {0x1p-10f, 0x1p10f};
        for (int k = 0; k < (sim ? 2 : 3); k++) {
            gb_scene *b = cornell();
            if (k < 2)
                transform_scene(b, scales[k], 0.0f);
            else
                transform_scene(b, 1.0f, 64.0f);
            float *ib = render(b, &o, mode ? &g : NULL, NULL);
            gb_metrics mt;
            gb_metrics_compute(ib, ia, res, res, &mt);
            double r = mt.relmse, m = mt.mean_ratio;
            printf("%s, %s: relMSE %.3g, mean ratio %.5f\n", mode ? "gbgi" : "pt",
                   k == 0 ? "scale 2^-10" : k == 1 ? "scale 2^10" : "moved by 64", r, m);
            assert_true(all_finite(ib, npx));
            if (k < 2) {
                assert_true(r < 1e-6);
                assert_true(fabs(m - 1.0) < 1e-4);
            } else {
                assert_true(fabs(m - 1.0) < 0.03);
            }
            free(ib);
            gb_scene_free(b);
        }
        free(ia);
        gb_scene_free(a);
    }
}

/* Progressive mode: the voxel scale shrinks from round to round and the error keeps falling as
 * rounds accumulate: 8× the rounds at least halve the relMSE against a pt reference (pure
 * variance would fall 8×; the bound leaves room for the reference's own noise and the bias
 * still left at 64 spp). */
static void test_gbgi_progressive_error_keeps_falling(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    gb_scene *s = cornell();
    const int w = 24, h = 24;
    gb_render_opts o;
    base_opts(&o, w, h, 2048, 32, 500);
    float *ref = render(s, &o, NULL, NULL);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = 4;
    g.progressive = 1;
    double prev = 0.0;
    for (uint32_t spp = 8; spp <= 64; spp *= 8) {
        base_opts(&o, w, h, spp, 32, 9);
        gb_gbgi_stats gs;
        float *img = render(s, &o, &g, &gs);
        gb_metrics m;
        gb_metrics_compute(img, ref, w, h, &m);
        printf("progressive: %u spp in %u rounds, relMSE %.5f\n", spp, gs.rounds, m.relmse);
        if (prev > 0.0)
            assert_true(m.relmse < 0.5 * prev);
        prev = m.relmse;
        free(img);
    }
    free(ref);
    gb_scene_free(s);
}

#ifdef GB_TEST_DEVICE
/* No result depends on the work-group size (issue 6): the same render with local sizes 16 and
 * 128 (every gbgi and graph kernel; the glossy floor voxelised, so that the direction bins and
 * the sample-by-sample gather run too) gives the same bytes. */
static void test_gbgi_same_image_for_any_work_group_size(void **state)
{
    NEED_DEVICE(state);
    gb_scene *s = cornell_specular();
    const int w = simulated(state) ? 10 : 20, h = simulated(state) ? 8 : 16; /* smaller on Oclgrind */
    gb_render_opts o;
    base_opts(&o, w, h, simulated(state) ? 2 : 4, 32, 61);
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    g.round_spp = o.spp;
    g.glossy_voxels = 1;
    setenv("GBGI_LOCAL_SIZE", "16", 1);
    float *a = render(s, &o, &g, NULL);
    setenv("GBGI_LOCAL_SIZE", "128", 1);
    float *b = render(s, &o, &g, NULL);
    unsetenv("GBGI_LOCAL_SIZE");
    assert_memory_equal(a, b, sizeof(float) * 3 * w * h);
    free(a);
    free(b);
    gb_scene_free(s);
}

/* The device graph against the host reference on the same pass 1 (same seed): the only
 * differences are the half-encoded Eb and T of the 64-byte device records and the device's
 * float rounding. Measured relMSE between them 3e-9 on the Cornell box, against ~1e-2 of noise
 * at these spp: the bound 1e-6 leaves the compression four orders of magnitude below what the
 * image would show. */
static void test_gbgi_device_matches_host(void **state)
{
    NEED_DEVICE(state);
    const int w = simulated(state) ? 10 : 32, h = simulated(state) ? 8 : 24; /* smaller on Oclgrind */
    for (int run = 0; run < 8; run++) {
        /* The specular scene, with camera-only samples (--aa 3), the split gather, the
         * specular scene's glossy metal floor voxelised (--glossy-voxels: direction bins and the
         * sample-by-sample gather), and the plastic box under a ceiling-sized light (its light
         * samples averaged as bounce light, GB_REC_WIDE_LIGHT); then the options that take the
         * kernels' other branches: the specular scene with --exact-gather, --voxel-filter box
         * and --no-indirect-ring, and the Lambertian box (its own program) with
         * --sharp-indirect and --voxel-refine 0; last the plastic box and the floor under
         * rough clearcoats, voxelised (--glossy-voxels): the coat in the voxels' BSDF and bins. */
        gb_scene *s = run == 2 || run == 4 || run == 7 ? cornell_plastic() : run == 6 ? cornell() : cornell_specular();
        if (run == 7) {
            gb_material *box = &s->materials[s->tri_material[20]], *floor = &s->materials[s->tri_material[0]];
            box->clearcoat = 1.0f;
            box->clearcoat_roughness = 0.5f;
            floor->clearcoat = 0.6f;
            floor->clearcoat_roughness = 0.45f;
        }
        if (run == 4) {
            gb_material panel = gb_sb_lambert(0.5f, 0.5f, 0.5f, 2.0f, 2.0f, 2.0f, 0);
            s->tri_material[2] = s->tri_material[3] = gb_sb_add_material(s, panel); /* the ceiling */
        }
        uint32_t aa = run == 1 ? 3u : 1u;
        gb_render_opts o;
        base_opts(&o, w, h, simulated(state) ? 4 : 8, 32, 77);
        gb_gbgi_opts g;
        gbgi_defaults(&g);
        g.round_spp = o.spp;
        g.aa = aa;
        g.glossy_voxels = run == 3 || run == 7;
        g.exact_gather = g.box_filter = g.no_ring = run == 5;
        g.sharp_indirect = run == 6;
        if (run == 6)
            g.refine = 0;
        gb_gbgi_stats gd, gh;
        float *dev = render(s, &o, &g, &gd);
        g.host_only = 1;
        float *host = render(s, &o, &g, &gh);
        gb_metrics m;
        gb_metrics_compute(dev, host, w, h, &m);
        printf("device vs host, run %d, aa %u: relMSE %.3g, max abs %.3g, %u vs %u voxels, %u B/record on the device\n",
               run, (unsigned)aa, m.relmse, m.max_abs_diff, (unsigned)gd.voxels, (unsigned)gh.voxels, gd.bytes_per_record);
        assert_int_equal(gd.voxels, gh.voxels);
        assert_int_equal(gd.edges, gh.edges);
        assert_true(gd.bytes_per_record <= 64);
        assert_true(m.relmse < 1e-6);
        assert_true(gd.peak_device_bytes > 0);
        free(dev);
        free(host);
        gb_scene_free(s);
    }
}
#endif

/* --emit-rays: gbgi estimates the emission its camera rays see directly as pt does, with the
 * same rays (gb_emission_rays, the same jitter sequences): camera rays only (max depth 1), a
 * light square whose outline crosses pixels, 6 spp with 5 rays each, the two images agree to
 * float rounding (the films add their passes in another order). */
static void test_gbgi_emit_rays_as_pt(void **state)
{
    NEED_DEVICE(state);
    gb_scene *s = gb_sb_light_square_scene();
    gb_render_opts o;
    base_opts(&o, 12, 10, 6, 1, 17);
    o.emit_rays = 5;
    gb_gbgi_opts g;
    gbgi_defaults(&g);
    float *a = render(s, &o, NULL, NULL), *b = render(s, &o, &g, NULL);
    double worst = 0.0, sum = 0.0;
    for (int i = 0; i < 3 * 12 * 10; i++) {
        double d = fabs((double)a[i] - b[i]);
        worst = d > worst ? d : worst;
        sum += a[i];
    }
    printf("emit rays: pt and gbgi differ by at most %.3g (image sum %.4g)\n", worst, sum);
    assert_true(sum > 0.0);
    assert_true(worst <= 1e-5);
    free(a);
    free(b);
    gb_sb_free(s);
}

/* ---- The environment light (scene/environment.h) in gbgi ---- */

/* A plane under a sky sees nothing but the sky, so voxels that share light samples and
 * continuations share them with records lit alike: gbgi's mean is ρ/π·E as pt's is, under a
 * uniform sky (E = π·L: ρ·L) and under the test sky map (its sun, turned 30°). gbgi's pixels
 * share samples, so its noise is estimated from the spread of the means of 4 seeds (16 spp,
 * 32²; measured: each seed within 1.1% of the exact value, the four −0.43% and −0.25% (1.3
 * standard errors), sixteen +0.02% and −0.07%); the bound is 4 standard errors of the mean
 * and 1%. */
static void test_gbgi_env_plane_under_sky(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    for (int map = 0; map < 2; map++) {
        gb_scene *s = gb_sb_sky_plane_scene(0.6f, 0.6f, 0.6f);
        float *sky = gb_sb_sky_texels(64, 32);
        const float L[3] = {1.0f, 1.0f, 1.0f};
        if (map)
            gb_sb_environment(s, 64, 32, sky, NULL, 1.0f, 30.0f);
        else
            gb_sb_environment(s, 0, 0, NULL, L, 1.0f, 0.0f);
        double E[3];
        gb_sb_env_irradiance_up(s->env, E);
        double expect = 0.6 / M_PI * (E[0] + E[1] + E[2]) / 3.0, m = 0.0, m2 = 0.0;
        const int seeds = 4;
        for (uint64_t seed = 1; seed <= (uint64_t)seeds; seed++) {
            gb_render_opts o;
            base_opts(&o, 32, 32, 16, 32, seed);
            gb_gbgi_opts g;
            gbgi_defaults(&g);
            g.round_spp = 16;
            float *gi = render(s, &o, &g, NULL);
            double v = mean_of(gi, 32 * 32);
            m += v / seeds;
            m2 += v * v / seeds;
            free(gi);
        }
        double se = sqrt(fmax(m2 - m * m, 0.0) / (seeds - 1));
        printf("gbgi plane under %s: mean %.5f over %d seeds (se %.5f), exact %.5f\n",
               map ? "the sky map" : "a uniform sky", m, seeds, se, expect);
        assert_true(fabs(m - expect) < 4.0 * se + 1e-6);
        assert_true(fabs(m / expect - 1.0) < 0.01);
        free(sky);
        gb_sb_free(s);
    }
}

/* An outdoor scene: a grey ground, two boxes, under the test sky (sun 35° up). */
static void env_box(gb_scene *s, const float *lo, const float *hi, uint32_t m)
{
    const float x0 = lo[0], y0 = lo[1], z0 = lo[2], x1 = hi[0], y1 = hi[1], z1 = hi[2];
    const float v[8][3] = {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0},
                           {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}};
    /* Faces counter-clockwise seen from outside. */
    static const int f[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 4, 7, 3}, {1, 2, 6, 5}, {3, 7, 6, 2}, {0, 1, 5, 4}};
    for (int i = 0; i < 6; i++)
        gb_sb_quad(s, v[f[i][0]], v[f[i][1]], v[f[i][2]], v[f[i][3]], m);
}

static gb_scene *env_outdoor_scene(float *sky)
{
    gb_scene *s = gb_sb_new();
    uint32_t ground = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    uint32_t red = gb_sb_add_material(s, gb_sb_lambert(0.7f, 0.25f, 0.2f, 0, 0, 0, 0));
    uint32_t white = gb_sb_add_material(s, gb_sb_lambert(0.8f, 0.8f, 0.8f, 0, 0, 0, 0));
    const float g0[3] = {-30, 0, -30}, g1[3] = {-30, 0, 30}, g2[3] = {30, 0, 30}, g3[3] = {30, 0, -30};
    gb_sb_quad(s, g0, g1, g2, g3, ground);
    const float a0[3] = {-0.5f, 0, -0.5f}, a1[3] = {0.5f, 1, 0.5f}, b0[3] = {0.9f, 0, -1.4f}, b1[3] = {1.5f, 2.2f, -0.8f};
    env_box(s, a0, a1, red);
    env_box(s, b0, b1, white);
    const float eye[3] = {-2.0f, 2.2f, 4.5f}, fwd[3] = {0.4f, -0.35f, -1}, up[3] = {0, 1, 0};
    gb_sb_camera(s, eye, fwd, up, 0.8f);
    gb_sb_finish(s);
    gb_sb_environment(s, 64, 32, sky, NULL, 1.0f, 200.0f);
    return s;
}

/* pt against gbgi outdoors: the two boxes on the ground under the test sky map (turned 200°:
 * the sun behind-left of the camera, both boxes casting sun shadows in view), the light
 * samples reaching the sun and the sky, the continuations that escape carrying the sky. At
 * 16 spp, 48×32, three seeds, against a 2048-spp pt reference: each image's mean within 1% of
 * the reference's (measured: pt within 0.7%, gbgi within 0.5%; the reference's own standard
 * error is ~0.05%) and gbgi's relMSE, summed over the seeds, under half of pt's (measured
 * 0.0108 against 0.0675: 0.16). */
static void test_gbgi_env_outdoor_close_to_pt(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    float *sky = gb_sb_sky_texels(64, 32);
    gb_scene *s = env_outdoor_scene(sky);
    const int w = 48, h = 32;
    gb_render_opts o;
    base_opts(&o, w, h, 2048, 32, 100);
    float *ref = render(s, &o, NULL, NULL);
    double sum_pt = 0.0, sum_gi = 0.0;
    for (uint64_t seed = 1; seed <= 3; seed++) {
        base_opts(&o, w, h, 16, 32, seed);
        float *pt = render(s, &o, NULL, NULL);
        gb_gbgi_opts g;
        gbgi_defaults(&g);
        g.round_spp = 16;
        float *gi = render(s, &o, &g, NULL);
        assert_true(all_finite(gi, w * h));
        gb_metrics mp, mg;
        gb_metrics_compute(pt, ref, w, h, &mp);
        gb_metrics_compute(gi, ref, w, h, &mg);
        printf("outdoor 16 spp, seed %llu: relMSE pt %.5f gbgi %.5f; means pt %.4f gbgi %.4f ref %.4f\n",
               (unsigned long long)seed, mp.relmse, mg.relmse, mp.mean_a, mg.mean_a, mp.mean_b);
        assert_true(fabs(mp.mean_ratio - 1.0) < 0.01);
        assert_true(fabs(mg.mean_ratio - 1.0) < 0.01);
        sum_pt += mp.relmse;
        sum_gi += mg.relmse;
        free(pt);
        free(gi);
    }
    printf("outdoor 16 spp: relMSE summed over 3 seeds pt %.5f gbgi %.5f (ratio %.2f)\n", sum_pt, sum_gi,
           sum_gi / sum_pt);
    assert_true(sum_gi < 0.5 * sum_pt);
    free(ref);
    free(sky);
    gb_sb_free(s);
}

int main(void)
{
    gb_log_set_level(GB_LOG_WARN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gbgi_emit_rays_as_pt),
        cmocka_unit_test(test_gbgi_furnace_rho_09),
        cmocka_unit_test(test_gbgi_furnace_rho_099),
        cmocka_unit_test(test_gbgi_furnace_corrugated),
        cmocka_unit_test(test_gbgi_cornell_beats_pt_at_equal_spp),
        cmocka_unit_test(test_gbgi_ring_lowers_error_under_sky),
        cmocka_unit_test(test_gbgi_camera_samples_lower_error),
        cmocka_unit_test(test_gbgi_split_gather_matches_exact),
        cmocka_unit_test(test_gbgi_tiny_voxels_match_pt_mean),
        cmocka_unit_test(test_gbgi_deterministic_across_threads),
        cmocka_unit_test(test_gbgi_specular_scene_close_to_pt),
        cmocka_unit_test(test_gbgi_metal_room_below_pt),
#ifndef GB_TEST_DEVICE /* host-only rules: once, in the cpu binary */
        cmocka_unit_test(test_gbgi_ring_table),
        cmocka_unit_test(test_gbgi_round_sizes),
        cmocka_unit_test(test_gbgi_ring_threshold),
        cmocka_unit_test(test_gbgi_auto_voxel_scale),
#endif
        cmocka_unit_test(test_gbgi_rounds_within_budget),
        cmocka_unit_test(test_gbgi_resume_equals_uninterrupted),
        cmocka_unit_test(test_gbgi_default_voxel_scale_applied),
        cmocka_unit_test(test_gbgi_hard_cases),
        cmocka_unit_test(test_gbgi_far_offset_and_tiny_triangles),
        cmocka_unit_test(test_gbgi_any_scale_same_image),
        cmocka_unit_test(test_gbgi_progressive_error_keeps_falling),
        cmocka_unit_test(test_gbgi_env_plane_under_sky),
        cmocka_unit_test(test_gbgi_env_outdoor_close_to_pt),
#ifdef GB_TEST_DEVICE
        cmocka_unit_test(test_gbgi_device_matches_host),
        cmocka_unit_test(test_gbgi_same_image_for_any_work_group_size),
#endif
    };
#ifdef GB_TEST_DEVICE
    return cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
#else
    return cmocka_run_group_tests(tests, NULL, NULL);
#endif
}
