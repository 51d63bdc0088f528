/* SPDX-License-Identifier: MIT */
/* What real glTF files use beyond the core material (issue 22, item 3): alphaMode MASK and BLEND
 * (cut-outs and stochastic transparency for camera, continuation and shadow rays, in both
 * integrators), KHR_texture_transform, texCoord 1 (TEXCOORD_1), COLOR_0 and
 * KHR_materials_clearcoat. The loader on the scenes of scenes/test/ (tools/make_test_scenes.py)
 * and on broken variants of them, and renders against closed forms. Built twice, as
 * test_gbgi: test_materials renders gbgi with its graph stages on the host reference (label
 * cpu), test_materials_cl (GB_TEST_DEVICE) on the OpenCL device; the rest (a few seconds) runs
 * in both. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
#include "graph/gbgi.h"
#include "image/film.h"
#include "scene/scene.h"
#include "support/cl_fixture.h"
#include "support/scene_build.h"
#include "trace/render.h"
#include "trace/shade.h"
#include "trace/tracer.h"

#define NEED_DEVICE(state) GB_CL_NEED_DEVICE(state)
#define NEED_DEVICE_STATISTICAL(state) GB_CL_NEED_DEVICE_STATISTICAL(state)

#define NEAR(a, b, tol) assert_true(fabs((double)(a) - (double)(b)) <= (tol))

/* ---- renders ------------------------------------------------------------------------------ */

enum { PT = 0, GBGI = 1 };

/* Renders s at res² (its camera 0) with pt or gbgi (one round) into rgb (3 floats a pixel,
 * caller frees). */
static float *render(const gb_scene *s, int res, uint32_t spp, int depth, int threads, int integrator,
                     uint64_t seed)
{
    gb_tracer *tr = NULL;
    assert_int_equal(gb_tracer_create(s, &tr), GB_OK);
    gb_render_opts o;
    memset(&o, 0, sizeof o);
    o.width = o.height = res;
    o.spp = spp;
    o.max_depth = depth;
    o.threads = threads;
    o.seed = seed;
    o.quiet = 1;
    gb_film film;
    assert_int_equal(gb_film_init(&film, res, res), GB_OK);
    gb_render_stats rs = {0};
    if (integrator == GBGI) {
        gb_gbgi_opts g;
        gb_gbgi_stats gs;
        gb_gbgi_opts_default(&g);
#ifdef GB_TEST_DEVICE
        g.host_only = 0;
#else
        g.host_only = 1;
#endif
        g.round_spp = spp;
        assert_int_equal(gb_gbgi_render(tr, &o, &g, &film, &rs, &gs), GB_OK);
    } else {
        assert_int_equal(gb_pt_render(tr, &o, &film, &rs), GB_OK);
    }
    assert_int_equal(rs.spp, spp);
    assert_int_equal(rs.nonfinite, 0);
    float *rgb = malloc(sizeof(float) * 3 * (size_t)res * (size_t)res);
    assert_non_null(rgb);
    gb_film_resolve(&film, rgb);
    gb_film_cleanup(&film);
    gb_tracer_destroy(tr);
    return rgb;
}

/* Mean of channel c (or of all three when c < 0) over the res² image. */
static double mean_of(const float *rgb, int res, int c)
{
    double s = 0.0;
    int n = res * res;
    for (int i = 0; i < n; i++)
        s += c < 0 ? (rgb[3 * i] + rgb[3 * i + 1] + rgb[3 * i + 2]) / 3.0 : rgb[3 * i + c];
    return s / n;
}

static const char *integrator_name(int integrator) { return integrator == GBGI ? "gbgi" : "pt"; }

/* ---- scenes built in code ----------------------------------------------------------------- */

/* A black surface: reflects, transmits and emits nothing (a path ends there). */
static gb_material black(void) { return gb_sb_lambert(0, 0, 0, 0, 0, 0, 0); }

/* The cut-out pattern: a 4×4 texture, nearest, repeated; alpha 0.2 at the 5 holes, 0.8
 * elsewhere, under alphaCutoff 0.5. Its texels are squares of 1/(4·period) world units when a
 * surface maps `period` world units to one repetition. */
#define HOLES (5.0 / 16.0)
static const int k_hole[16] = {0, 1, 0, 0, /* row 0 */
                               0, 0, 1, 0, /* row 1 */
                               1, 0, 0, 0, /* row 2 */
                               0, 0, 1, 1};
static gb_material mask_material(gb_scene *s, gb_material m)
{
    float rgba[64];
    for (int i = 0; i < 16; i++) {
        rgba[4 * i] = rgba[4 * i + 1] = rgba[4 * i + 2] = 1.0f;
        rgba[4 * i + 3] = k_hole[i] ? 0.2f : 0.8f;
    }
    m.base_color_tex = gb_sb_add_texture(s, 4, 4, rgba, 1, GB_WRAP_REPEAT);
    m.alpha_mode = GB_ALPHA_MASK;
    m.alpha_cutoff = 0.5f;
    return m;
}

/* The square [-h, h]² of the plane z = z, facing +z, with u = (x − x0)/period and
 * v = (y0 − y)/period at its corners, so that one repetition of a texture covers period². */
static void quad_z(gb_scene *s, float z, float h, float x0, float y0, float period, uint32_t mat)
{
    const float p0[3] = {-h, -h, z}, p1[3] = {h, -h, z}, p2[3] = {h, h, z}, p3[3] = {-h, h, z};
    const float uv[8] = {(-h - x0) / period, (y0 + h) / period, (h - x0) / period, (y0 + h) / period,
                         (h - x0) / period,  (y0 - h) / period, (-h - x0) / period, (y0 - h) / period};
    gb_sb_quad_uv(s, p0, p1, p2, p3, uv, mat);
}

/* The square [-h, h]² of the plane y = y (x and z), facing +y (up) or −y, with u = (x + h)/period,
 * v = (z + h)/period. */
static void quad_y(gb_scene *s, float y, float h, float period, int up, uint32_t mat)
{
    const float a[3] = {-h, y, h}, b[3] = {h, y, h}, c[3] = {h, y, -h}, d[3] = {-h, y, -h};
    const float uv_up[8] = {0, 2 * h / period, 2 * h / period, 2 * h / period, 2 * h / period, 0, 0, 0};
    const float uv_dn[8] = {0, 2 * h / period, 0, 0, 2 * h / period, 0, 2 * h / period, 2 * h / period};
    if (up)
        gb_sb_quad_uv(s, a, b, c, d, uv_up, mat);
    else
        gb_sb_quad_uv(s, a, d, c, b, uv_dn, mat);
}

/* Camera at the origin looking down −z with a 90° field: the plane z = −1 fills [-1, 1]², 16
 * pixels a unit at 32². */
static void camera_z(gb_scene *s)
{
    const float o[3] = {0, 0, 0}, f[3] = {0, 0, -1}, up[3] = {0, 1, 0};
    gb_sb_camera(s, o, f, up, (float)(M_PI / 2));
}

/* Camera at height 0.5 looking straight down with a 90° field: it sees the floor's [-0.5, 0.5]²,
 * 32 pixels a unit at 32². */
static void camera_down(gb_scene *s)
{
    const float o[3] = {0, 0.5f, 0}, f[3] = {0, -1, 0}, up[3] = {0, 0, -1};
    gb_sb_camera(s, o, f, up, (float)(M_PI / 2));
}

/* An emitter of radiance 1 behind everything at z = −2, facing the camera (camera_z). */
static void backdrop(gb_scene *s)
{
    uint32_t m = gb_sb_add_material(s, gb_sb_lambert(0, 0, 0, 1, 1, 1, 0));
    quad_z(s, -2.0f, 5.0f, 0.0f, 0.0f, 1.0f, m);
}

/* ---- alphaMode MASK ----------------------------------------------------------------------- */

/* The camera sees the emitter (radiance 1) through the holes of a black MASK plane that fills
 * its view: 4 repetitions of the pattern over [-1, 1], its texels 2 pixels wide at 32² and
 * aligned with them, so every pixel is a hole or not whatever its jitter: the image mean is the
 * hole fraction 5/16 exactly (float rounding only), in pt and in gbgi (whose camera rays alone
 * see the emitter: nothing else scatters). Without the filter it is 0. */
static void mask_camera(int integrator)
{
    gb_scene *s = gb_sb_new();
    backdrop(s);
    uint32_t m = gb_sb_add_material(s, mask_material(s, black()));
    quad_z(s, -1.0f, 1.5f, -1.0f, 1.0f, 0.5f, m);
    camera_z(s);
    gb_sb_finish(s);
    float *img = render(s, 32, 4, 8, 2, integrator, 1);
    double mean = mean_of(img, 32, -1);
    printf("%s: MASK plane before an emitter: mean %.6f, hole fraction %.6f\n", integrator_name(integrator), mean,
           HOLES);
    NEAR(mean, HOLES, 1e-4);
    free(img);
    gb_sb_free(s);
}

static void test_alpha_mask_camera_rays_pt(void **state)
{
    (void)state;
    mask_camera(PT);
}

static void test_alpha_mask_camera_rays_gbgi(void **state)
{
    NEED_DEVICE(state);
    mask_camera(GBGI);
}

/* A directional light (irradiance π, straight down) shines through the MASK plane at height 1
 * onto a white-ish floor (albedo 0.5): the lit floor has radiance 0.5, the shadow 0, and the
 * plane's shadow is the pattern itself, its texels 4 pixels wide and aligned with them in the
 * camera's view (2 repetitions). Nothing else lights the floor (the plane is black, nothing is
 * above it), so the mean is 0.5 · 5/16 at every depth. pt: exact up to float rounding (its
 * shadow rays alone carry the light). gbgi borrows light samples within voxels that straddle
 * the pattern; its mean agrees within 2% (measured 1.0001 of it). */
static void mask_shadow(int integrator)
{
    gb_scene *s = gb_sb_new();
    uint32_t floor_m = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    uint32_t m = gb_sb_add_material(s, mask_material(s, black()));
    quad_y(s, 0.0f, 3.0f, 1.0f, 1, floor_m);
    quad_y(s, 1.0f, 3.0f, 0.5f, 1, m);
    const float down[3] = {0, -1, 0};
    gb_sb_directional_light(s, down, (float)M_PI, (float)M_PI, (float)M_PI);
    camera_down(s);
    gb_sb_finish(s);
    float *img = render(s, 32, 8, 8, 2, integrator, 2);
    double mean = mean_of(img, 32, -1), expect = 0.5 * HOLES;
    printf("%s: floor under a MASK plane, directional light: mean %.6f, expected %.6f\n",
           integrator_name(integrator), mean, expect);
    NEAR(mean, expect, integrator == PT ? 1e-4 : 0.02 * expect);
    free(img);
    gb_sb_free(s);
}

static void test_alpha_mask_shadow_rays_pt(void **state)
{
    (void)state;
    mask_shadow(PT);
}

static void test_alpha_mask_shadow_rays_gbgi(void **state)
{
    NEED_DEVICE(state);
    mask_shadow(GBGI);
}

/* An emissive panel (radiance 1, 6×6, height 2, facing down) lights the floor through the MASK
 * plane at height 1: light arrives by shadow rays (NEE) and by continuation rays that hit the
 * panel through the holes, weighted by MIS. For every direction, the plane's visibility averaged
 * over one period of floor positions is the hole fraction; the camera sees two periods, and the
 * panel's edges (the only place where visibility and direction do not separate) are at grazing
 * angles: the mean is 5/16 of the same scene's without the plane within 1.5% (4 seeds at
 * 32², 256 spp: 0.999, 1.005, 0.999, 0.999 of it; at 64 spp the ratio's noise was 0.8%). gbgi
 * at 64 spp against pt at 256 on the masked scene: 2% (4 seeds: 1.005, 0.996, 0.994, 1.000;
 * at 16 spp, with its larger voxels, gbgi was 0.5–2.8% brighter). */
static float *area_light_scene(int with_mask, int integrator, uint32_t spp)
{
    gb_scene *s = gb_sb_new();
    uint32_t floor_m = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    uint32_t light_m = gb_sb_add_material(s, gb_sb_lambert(0, 0, 0, 1, 1, 1, 0));
    quad_y(s, 0.0f, 3.0f, 1.0f, 1, floor_m);
    quad_y(s, 2.0f, 3.0f, 1.0f, 0, light_m);
    if (with_mask) {
        uint32_t m = gb_sb_add_material(s, mask_material(s, black()));
        quad_y(s, 1.0f, 3.0f, 0.5f, 1, m);
    }
    camera_down(s);
    gb_sb_finish(s);
    float *img = render(s, 32, spp, 8, 2, integrator, 3);
    gb_sb_free(s);
    return img;
}

static void test_alpha_mask_continuation_rays_pt(void **state)
{
    (void)state;
    float *open = area_light_scene(0, PT, 256), *masked = area_light_scene(1, PT, 256);
    double mo = mean_of(open, 32, -1), mm = mean_of(masked, 32, -1);
    printf("pt: area light through a MASK plane: mean %.5f, open %.5f, ratio %.5f (hole fraction %.5f)\n", mm, mo,
           mm / mo, HOLES);
    assert_true(fabs(mm / (HOLES * mo) - 1.0) < 0.015);
    free(open);
    free(masked);
}

static void test_alpha_mask_gbgi_matches_pt(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    float *ref = area_light_scene(1, PT, 256), *img = area_light_scene(1, GBGI, 64);
    double mr = mean_of(ref, 32, -1), mg = mean_of(img, 32, -1);
    printf("area light through a MASK plane: gbgi mean %.5f, pt %.5f\n", mg, mr);
    assert_true(fabs(mg / mr - 1.0) < 0.02);
    free(ref);
    free(img);
}

/* An emissive MASK panel (the pattern at 20 repetitions a unit) lights the floor: a light sample
 * on a hole must bring nothing, as a continuation ray passes it. Every floor point sees the
 * panel's pattern far finer than its distance, so the mean is 11/16 (the panel's opaque part)
 * of the open panel's within 1% (measured 0.9985 of it); light samples that ignored the holes
 * gave 1.43 times it (measured). */
static float *masked_emitter_scene(int masked)
{
    gb_scene *s = gb_sb_new();
    uint32_t floor_m = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    gb_material lm = gb_sb_lambert(0, 0, 0, 1, 1, 1, 0);
    uint32_t light_m = gb_sb_add_material(s, masked ? mask_material(s, lm) : lm);
    quad_y(s, 0.0f, 3.0f, 1.0f, 1, floor_m);
    quad_y(s, 1.0f, 0.5f, 0.05f, 0, light_m);
    camera_down(s);
    gb_sb_finish(s);
    float *img = render(s, 32, 64, 8, 2, PT, 4);
    gb_sb_free(s);
    return img;
}

static void test_alpha_mask_emitter_light_samples(void **state)
{
    (void)state;
    float *open = masked_emitter_scene(0), *masked = masked_emitter_scene(1);
    double mo = mean_of(open, 32, -1), mm = mean_of(masked, 32, -1);
    printf("pt: floor lit by a MASK emitter: mean %.5f, open %.5f, ratio %.5f (hole fraction %.5f)\n", mm, mo,
           mm / mo, 1.0 - HOLES);
    assert_true(fabs(mm / ((1.0 - HOLES) * mo) - 1.0) < 0.01);
    free(open);
    free(masked);
}

/* MASK alpha is baseColorFactor.a × texture.a × COLOR_0.a: a plane filling the view with no
 * texture, COLOR_0 alpha 0 at x = −1 rising linearly to 1 at x = 1, cutoff 0.3: holes where
 * x < −0.4, 30% of the view. Pixel jitter resolves the one pixel column the edge crosses. */
static void test_alpha_mask_vertex_color_alpha(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_new();
    backdrop(s);
    gb_material mm = black();
    mm.alpha_mode = GB_ALPHA_MASK;
    mm.alpha_cutoff = 0.3f;
    uint32_t m = gb_sb_add_material(s, mm);
    uint32_t first = s->num_vertices;
    quad_z(s, -1.0f, 1.0f, 0.0f, 0.0f, 1.0f, m);
    s->colors = calloc(4 * (size_t)s->num_vertices, sizeof(float));
    assert_non_null(s->colors);
    for (uint32_t v = 0; v < s->num_vertices; v++) {
        float a = v >= first ? 0.5f * (s->positions[3 * v] + 1.0f) : 1.0f;
        s->colors[4 * v] = s->colors[4 * v + 1] = s->colors[4 * v + 2] = 1.0f;
        s->colors[4 * v + 3] = a;
    }
    camera_z(s);
    gb_sb_finish(s);
    float *img = render(s, 32, 16, 4, 2, PT, 5);
    double mean = mean_of(img, 32, -1);
    printf("pt: COLOR_0 alpha ramp under cutoff 0.3: mean %.5f, expected 0.3\n", mean);
    NEAR(mean, 0.3, 2e-3);
    free(img);
    gb_sb_free(s);
}

/* OPAQUE ignores alpha: the same plane with alpha 0 everywhere (factor, texture) hides the
 * emitter completely. */
static void test_alpha_opaque_ignores_alpha(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_new();
    backdrop(s);
    gb_material mm = mask_material(s, black());
    mm.alpha_mode = GB_ALPHA_OPAQUE;
    mm.base_alpha = 0.0f;
    uint32_t m = gb_sb_add_material(s, mm);
    quad_z(s, -1.0f, 1.5f, -1.0f, 1.0f, 0.5f, m);
    camera_z(s);
    gb_sb_finish(s);
    float *img = render(s, 16, 2, 8, 2, PT, 6);
    assert_true(mean_of(img, 16, -1) == 0.0);
    free(img);
    gb_sb_free(s);
}

/* ---- alphaMode BLEND ---------------------------------------------------------------------- */

/* Two black BLEND planes (alpha 0.3 and 0.5) before the emitter: a camera ray reaches it with
 * probability 0.7 · 0.5 = 0.35. Each camera ray is one Bernoulli trial: at 32², 64 spp the mean
 * has a standard error of 0.0018 in pt (less in gbgi, whose 4 emission rays per sample decide
 * apart); 0.008 is 4.4 of pt's. The same command gives the same bytes with 1 and 2 threads. */
static gb_scene *blend_scene(void)
{
    gb_scene *s = gb_sb_new();
    backdrop(s);
    gb_material a = black(), b = black();
    a.alpha_mode = b.alpha_mode = GB_ALPHA_BLEND;
    a.base_alpha = 0.3f;
    b.base_alpha = 0.5f;
    uint32_t ma = gb_sb_add_material(s, a), mb = gb_sb_add_material(s, b);
    quad_z(s, -1.0f, 1.5f, 0.0f, 0.0f, 1.0f, ma);
    quad_z(s, -1.5f, 2.0f, 0.0f, 0.0f, 1.0f, mb);
    camera_z(s);
    gb_sb_finish(s);
    return s;
}

static void blend_camera(int integrator)
{
    gb_scene *s = blend_scene();
    float *img = render(s, 32, 64, 8, 2, integrator, 7);
    float *img1 = render(s, 32, 64, 8, 1, integrator, 7);
    double mean = mean_of(img, 32, -1);
    printf("%s: two BLEND planes (alpha 0.3, 0.5) before an emitter: mean %.5f, expected 0.35\n",
           integrator_name(integrator), mean);
    NEAR(mean, 0.35, 0.008);
    assert_memory_equal(img, img1, sizeof(float) * 3 * 32 * 32);
    free(img);
    free(img1);
    gb_sb_free(s);
}

static void test_alpha_blend_camera_rays_pt(void **state)
{
    (void)state;
    blend_camera(PT);
}

static void test_alpha_blend_camera_rays_gbgi(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    blend_camera(GBGI);
}

/* A BLEND plane of alpha 0.4 between the directional light and the floor passes 60% of its
 * light: floor radiance 0.5 · 0.6 = 0.3. pt: each light sample is one trial (standard error of
 * the mean 0.0017 at 32², 32 spp; bound 0.007). gbgi: 3%, as for the MASK shadow. */
static void blend_shadow(int integrator)
{
    gb_scene *s = gb_sb_new();
    uint32_t floor_m = gb_sb_add_material(s, gb_sb_lambert(0.5f, 0.5f, 0.5f, 0, 0, 0, 0));
    gb_material bm = black();
    bm.alpha_mode = GB_ALPHA_BLEND;
    bm.base_alpha = 0.4f;
    uint32_t m = gb_sb_add_material(s, bm);
    quad_y(s, 0.0f, 3.0f, 1.0f, 1, floor_m);
    quad_y(s, 1.0f, 3.0f, 1.0f, 1, m);
    const float down[3] = {0, -1, 0};
    gb_sb_directional_light(s, down, (float)M_PI, (float)M_PI, (float)M_PI);
    camera_down(s);
    gb_sb_finish(s);
    float *img = render(s, 32, 32, 8, 2, integrator, 8);
    double mean = mean_of(img, 32, -1);
    printf("%s: floor under a BLEND plane (alpha 0.4): mean %.5f, expected 0.3\n", integrator_name(integrator), mean);
    NEAR(mean, 0.3, integrator == PT ? 0.007 : 0.03 * 0.3);
    free(img);
    gb_sb_free(s);
}

static void test_alpha_blend_shadow_rays_pt(void **state)
{
    (void)state;
    blend_shadow(PT);
}

static void test_alpha_blend_shadow_rays_gbgi(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    blend_shadow(GBGI);
}

/* ---- COLOR_0 ------------------------------------------------------------------------------ */

/* A quad filling the view (base colour factor 0.8, COLOR_0 red, green, blue and white at its
 * corners) lit head-on by a directional light of irradiance π: its radiance is base × colour,
 * and the image mean of each channel is 0.8 × the area mean of the interpolated colours, the
 * mean of the two triangles' vertex means: (0.5, 1/3, 0.5) × 0.8. Only the pixel sampling of a
 * linear ramp is left (stratified: < 1e-3). */
static void test_vertex_colors_tint_base_color(void **state)
{
    (void)state;
    gb_scene *s = gb_sb_new();
    uint32_t m = gb_sb_add_material(s, gb_sb_lambert(0.8f, 0.8f, 0.8f, 0, 0, 0, 0));
    const float p0[3] = {-1, -1, -1}, p1[3] = {1, -1, -1}, p2[3] = {1, 1, -1}, p3[3] = {-1, 1, -1};
    gb_sb_quad(s, p0, p1, p2, p3, m);
    /* Corners of the two triangles (p0 p1 p2) and (p0 p2 p3), as gb_sb_quad lays them out. */
    static const float corner[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
    static const int order[6] = {0, 1, 2, 0, 2, 3};
    s->colors = malloc(4 * sizeof(float) * s->num_vertices);
    assert_non_null(s->colors);
    for (int v = 0; v < 6; v++) {
        memcpy(&s->colors[4 * v], corner[order[v]], 3 * sizeof(float));
        s->colors[4 * v + 3] = 1.0f;
    }
    const float dir[3] = {0, 0, -1};
    gb_sb_directional_light(s, dir, (float)M_PI, (float)M_PI, (float)M_PI);
    camera_z(s);
    gb_sb_finish(s);
    float *img = render(s, 32, 16, 2, 2, PT, 9);
    const double expect[3] = {0.8 * 0.5, 0.8 / 3.0, 0.8 * 0.5};
    for (int c = 0; c < 3; c++) {
        double mean = mean_of(img, 32, c);
        printf("pt: COLOR_0 quad, channel %d: mean %.5f, expected %.5f\n", c, mean, expect[c]);
        NEAR(mean, expect[c], 1e-3);
    }
    free(img);
    gb_sb_free(s);
}

/* ---- KHR_materials_clearcoat -------------------------------------------------------------- */

/* The closed furnace (a cube room, every wall emitting Le = 0.1 from both faces, base albedo
 * 0.5) under a mirror coat of factor 1: with the coat's share c·F(μ) reflecting the uniform
 * radiance L and attenuating both the emission and the base, L = (1 − cF)(Le + ρL) + cF·L,
 * so L = Le/(1 − ρ) = 0.2 whatever F: any error in the coat's weight, its emission attenuation
 * or its sampling shows. Flat walls (no shading-normal leaks). Tolerance 1.5%: 4 seeds at 16²,
 * 64 spp gave 1.003, 1.004, 1.000, 1.002 (pt) and 0.996, 0.997, 0.999, 1.003 (gbgi, which
 * traces coated vertices as near-specular chains); a coat without its emission attenuation
 * gave 1.07 (measured: pt 0.2139). */
static void coat_furnace(int integrator)
{
    gb_scene *s = gb_sb_new();
    gb_material mt = gb_sb_lambert(0.5f, 0.5f, 0.5f, 0.1f, 0.1f, 0.1f, 1);
    mt.clearcoat = 1.0f;
    mt.clearcoat_roughness = 0.0f;
    uint32_t m = gb_sb_add_material(s, mt);
    gb_sb_box_inward(s, 1.0f, m);
    const float c[3] = {0, 0, 0}, fwd[3] = {0.3f, 0.2f, -1}, up[3] = {0, 1, 0};
    gb_sb_camera(s, c, fwd, up, 1.2f);
    gb_sb_finish(s);
    float *img = render(s, 16, 64, 1000, 2, integrator, 10);
    double mean = mean_of(img, 16, -1);
    printf("%s: clearcoat furnace: mean %.5f, expected 0.2\n", integrator_name(integrator), mean);
    assert_true(fabs(mean / 0.2 - 1.0) < 0.015);
    free(img);
    gb_sb_free(s);
}

static void test_clearcoat_furnace_pt(void **state)
{
    (void)state;
    coat_furnace(PT);
}

static void test_clearcoat_furnace_gbgi(void **state)
{
    NEED_DEVICE_STATISTICAL(state);
    coat_furnace(GBGI);
}

/* ---- the loader --------------------------------------------------------------------------- */

static char g_log[65536];

static void path_of(char *out, size_t n, const char *file)
{
    const char *src = getenv("GBGI_SOURCE_DIR");
    snprintf(out, n, "%s/scenes/test/%s", src && *src ? src : GB_SOURCE_DIR, file);
}

/* Loads scenes/test/<file>, or its text with the first `from` replaced by `to` (from memory),
 * with the log captured in g_log. */
static gb_status load_variant(const char *file, const char *from, const char *to, gb_scene **out)
{
    char path[4096];
    path_of(path, sizeof path, file);
    memset(g_log, 0, sizeof g_log);
    FILE *f = fmemopen(g_log, sizeof g_log - 1, "w");
    assert_non_null(f);
    gb_log_set_stream(f);
    gb_log_clear_last_error();
    gb_status st;
    if (!from) {
        st = gb_scene_load(path, NULL, out);
    } else {
        char *text = NULL;
        size_t n = 0;
        assert_int_equal(gb_file_read_all(path, &text, &n), GB_OK);
        char *at = strstr(text, from);
        assert_non_null(at);
        size_t nf = strlen(from), nt = strlen(to), m = n - nf + nt;
        char *var = malloc(m + 1);
        assert_non_null(var);
        memcpy(var, text, (size_t)(at - text));
        memcpy(var + (at - text), to, nt);
        memcpy(var + (at - text) + nt, at + nf, n - (size_t)(at - text) - nf);
        var[m] = '\0';
        st = gb_scene_load_memory(file, var, m, NULL, NULL, out);
        free(var);
        gb_free(text);
    }
    fflush(f);
    gb_log_set_stream(NULL);
    fclose(f);
    return st;
}

static gb_scene *load_ok(const char *file)
{
    gb_scene *s = NULL;
    gb_status st = load_variant(file, NULL, NULL, &s);
    if (st != GB_OK)
        fail_msg("%s: %s: %s", file, gb_status_name(st), gb_log_last_error());
    return s;
}

/* Triangle and barycentrics of point (x, y) of quad k of a make_test_scenes.py quad list (quad
 * k's triangles are 2k = (0,0) (1,0) (1,1) and 2k + 1 = (0,0) (1,1) (0,1), in its own frame). */
static void quad_point(uint32_t k, float x, float y, uint32_t *tri, float *b1, float *b2)
{
    if (x >= y) {
        *tri = 2 * k;
        *b1 = x - y;
        *b2 = y;
    } else {
        *tri = 2 * k + 1;
        *b1 = x;
        *b2 = y - x;
    }
}

/* alpha_modes.gltf: the modes, cutoffs and factors, and the coverage the rays see: OPAQUE 1
 * whatever its alpha; MASK (cutoff 0.6) 1 or 0 at each texel centre of its 2×2 alpha texture
 * times factor 0.9 (0.23, 0.67 / 0.9, 0); BLEND its alpha 0.3; MASK with the default cutoff 0.5. */
static void test_gltf_alpha_modes(void **state)
{
    (void)state;
    gb_scene *s = load_ok("alpha_modes.gltf");
    assert_int_equal(s->num_materials, 4);
    assert_int_equal(s->materials[0].alpha_mode, GB_ALPHA_OPAQUE);
    NEAR(s->materials[0].base_alpha, 0.2, 1e-6);
    assert_int_equal(s->materials[1].alpha_mode, GB_ALPHA_MASK);
    NEAR(s->materials[1].alpha_cutoff, 0.6, 1e-6);
    NEAR(s->materials[1].base_alpha, 0.9, 1e-6);
    assert_int_equal(s->materials[2].alpha_mode, GB_ALPHA_BLEND);
    NEAR(s->materials[2].base_alpha, 0.3, 1e-6);
    assert_int_equal(s->materials[3].alpha_mode, GB_ALPHA_MASK);
    NEAR(s->materials[3].alpha_cutoff, 0.5, 0.0);
    static const float texel[4][2] = {{0.25f, 0.25f}, {0.75f, 0.25f}, {0.25f, 0.75f}, {0.75f, 0.75f}};
    static const float mask[4] = {0, 1, 1, 0};
    for (int t = 0; t < 4; t++) {
        uint32_t tri;
        float b1, b2;
        quad_point(0, texel[t][0], texel[t][1], &tri, &b1, &b2);
        assert_true(gb_surface_coverage(s, tri, b1, b2) == 1.0f);
        quad_point(1, texel[t][0], texel[t][1], &tri, &b1, &b2);
        assert_true(gb_surface_coverage(s, tri, b1, b2) == mask[t]);
        quad_point(2, texel[t][0], texel[t][1], &tri, &b1, &b2);
        NEAR(gb_surface_coverage(s, tri, b1, b2), 0.3, 1e-6);
        quad_point(3, texel[t][0], texel[t][1], &tri, &b1, &b2);
        assert_true(gb_surface_coverage(s, tri, b1, b2) == 1.0f);
    }
    assert_null(strstr(g_log, "alphaMode")); /* no "ignored" warning any more */
    gb_scene_free(s);
}

/* texture_transform.gltf (see make_test_scenes.py): the mappings as loaded, and the lookups
 * through them. The extension's example (offset (0, 1), rotation π/2, scale ½) must land in
 * the image's lower-left quadrant (texel (0, 1), blue) for every point of the mesh: the
 * opposite rotation would land in the upper right (green) under the repeat wrap. */
static void test_gltf_texture_transform_maps(void **state)
{
    (void)state;
    gb_scene *s = load_ok("texture_transform.gltf");
    assert_non_null(s->tex_maps);
    assert_non_null(s->uvs1);
    const gb_tex_map *m0 = &s->tex_maps[0 * GB_TEX_SLOTS + GB_TEX_EMISSIVE];
    const gb_tex_map *m2 = &s->tex_maps[2 * GB_TEX_SLOTS + GB_TEX_EMISSIVE];
    const gb_tex_map *m3 = &s->tex_maps[3 * GB_TEX_SLOTS + GB_TEX_EMISSIVE];
    assert_int_equal(m0->texcoord, 0);
    assert_int_equal(m0->transformed, 1);
    static const float want0[6] = {0.0f, 0.5f, 0.0f, -0.5f, 0.0f, 1.0f};
    for (int k = 0; k < 6; k++)
        NEAR(m0->m[k], want0[k], 1e-7);
    assert_int_equal(m2->texcoord, 1);
    assert_int_equal(m2->transformed, 0);
    assert_int_equal(m3->texcoord, 1); /* the transform's texCoord overrides the textureInfo's */
    static const float want3[6] = {0.5f, 0.0f, 0.5f, 0.0f, 1.0f, 0.0f};
    for (int k = 0; k < 6; k++)
        NEAR(m3->m[k], want3[k], 1e-7);
    const int tex = s->materials[0].emissive_tex;
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 5; j++) {
            float uv[4] = {0.05f + 0.225f * (float)i, 0.05f + 0.225f * (float)j, 0.0f, 0.0f}, rgba[4];
            gb_material_texture(s, 0, GB_TEX_EMISSIVE, tex, uv, rgba);
            assert_true(rgba[0] == 0.0f && rgba[1] == 0.0f && rgba[2] == 1.0f);
        }
    gb_scene_free(s);
}

/* The same scene rendered (emission only, max_depth 1 from its extras): at the centre of each
 * quarter of each quad, the texel colour that the quad's mapping gives (make_test_scenes.py):
 * quad 0 blue everywhere; quad 1 the image turned (on screen, where the quad's v = 0 is its bottom
 * edge: yellow, green over blue, red); quad 2 the plain image through TEXCOORD_1 (blue, yellow
 * over red, green) although its TEXCOORD_0 points at yellow; quad 3 the right column through the
 * override (yellow over green) although its TEXCOORD_0 points at red. */
static void test_gltf_texture_transform_render(void **state)
{
    (void)state;
    gb_scene *s = load_ok("texture_transform.gltf");
    assert_int_equal(s->width, 32);
    float *img = render(s, 32, 4, s->max_depth, 2, PT, 11);
    enum { R, G, B, Y };
    static const float col[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}};
    /* Per quad (top left, top right, bottom left, bottom right on screen): its quarters' colours
     * in the order top left, top right, bottom left, bottom right on screen. */
    static const int want[4][4] = {{B, B, B, B}, {Y, G, B, R}, {B, Y, R, G}, {Y, Y, G, G}};
    static const float origin[4][2] = {{-0.95f, 0.05f}, {0.05f, 0.05f}, {-0.95f, -0.95f}, {0.05f, -0.95f}};
    for (int q = 0; q < 4; q++)
        for (int k = 0; k < 4; k++) {
            float x = origin[q][0] + 0.9f * (k % 2 ? 0.75f : 0.25f), y = origin[q][1] + 0.9f * (k < 2 ? 0.75f : 0.25f);
            int px = (int)floorf((x + 1.0f) * 16.0f), py = (int)floorf((1.0f - y) * 16.0f);
            const float *p = &img[3 * (py * 32 + px)];
            if (p[0] != col[want[q][k]][0] || p[1] != col[want[q][k]][1] || p[2] != col[want[q][k]][2])
                fail_msg("quad %d quarter %d (pixel %d, %d): (%g, %g, %g)", q, k, px, py, p[0], p[1], p[2]);
        }
    free(img);
    gb_scene_free(s);
}

/* vertex_colors.gltf: COLOR_0 as float VEC3 (alpha 1), normalized u8 and u16 VEC4, and a quad
 * without (opaque white); four vertices per quad, in order. */
static void test_gltf_vertex_colors(void **state)
{
    (void)state;
    gb_scene *s = load_ok("vertex_colors.gltf");
    assert_int_equal(s->num_vertices, 16);
    assert_non_null(s->colors);
    const float *c = s->colors;
    static const float f3[4][4] = {{1, 0.5f, 0.25f, 1}, {0, 1, 0, 1}, {0, 0, 1, 1}, {1, 1, 1, 1}};
    static const float u8[4][4] = {{1, 128 / 255.0f, 0, 1}, {0, 1, 0, 128 / 255.0f}, {0, 0, 1, 0}, {1, 1, 1, 1}};
    static const float u16[4][4] = {
        {1, 32768 / 65535.0f, 0, 1}, {0, 1, 0, 16384 / 65535.0f}, {0, 0, 1, 0}, {1, 1, 1, 1}};
    for (int v = 0; v < 4; v++)
        for (int k = 0; k < 4; k++) {
            NEAR(c[4 * v + k], f3[v][k], 1e-6);
            NEAR(c[4 * (4 + v) + k], u8[v][k], 1e-6);
            NEAR(c[4 * (8 + v) + k], u16[v][k], 1e-6);
            NEAR(c[4 * (12 + v) + k], 1.0, 0.0);
        }
    /* Files without COLOR_0 or TEXCOORD_1 get neither array. */
    gb_scene *q = load_ok("quad_u16.gltf");
    assert_null(q->colors);
    assert_null(q->uvs1);
    gb_scene_free(q);
    gb_scene_free(s);
}

/* clearcoat.gltf: the factors, both textures (the roughness one through TEXCOORD_1 and a scale 2
 * transform), a warning for the unsupported normal texture, and the BSDF a hit gets: factor ×
 * texture R (linear 128/255), roughness × texture G (64/255), α = roughness². The file requires
 * the extension. */
static void test_gltf_clearcoat(void **state)
{
    (void)state;
    gb_scene *s = load_ok("clearcoat.gltf");
    const gb_material *m = &s->materials[0];
    NEAR(m->clearcoat, 0.8, 1e-6);
    NEAR(m->clearcoat_roughness, 0.25, 1e-6);
    assert_true(m->clearcoat_tex >= 0 && m->clearcoat_rough_tex >= 0);
    const gb_tex_map *mr = &s->tex_maps[GB_TEX_CLEARCOAT_ROUGH];
    assert_int_equal(mr->texcoord, 1);
    assert_int_equal(mr->transformed, 1);
    NEAR(mr->m[0], 2.0, 1e-6);
    NEAR(mr->m[4], 2.0, 1e-6);
    assert_non_null(strstr(g_log, "clearcoatNormalTexture is not supported"));
    gb_tracer *tr = NULL;
    assert_int_equal(gb_tracer_create(s, &tr), GB_OK);
    gb_ray_hit h = {1.0f, 0.3f, 0.2f, 0};
    gb_surface sf;
    gb_surface_from_hit(tr, &h, &sf);
    NEAR(sf.bsdf.clearcoat, 0.8 * 128.0 / 255.0, 1e-6);
    double r = 0.25 * 64.0 / 255.0;
    NEAR(sf.bsdf.clearcoat_alpha, r * r, 1e-7);
    gb_tracer_destroy(tr);
    gb_scene_free(s);
}

/* Broken variants of the scenes: each a clear error that names the file, the material and what
 * is wrong. */
static void test_gltf_rejects_bad_material_features(void **state)
{
    (void)state;
    static const struct {
        const char *file, *from, *to, *message;
    } cases[] = {
        {"alpha_modes.gltf", "\"BLEND\"", "\"GLASS\"", "material 2: alphaMode \"GLASS\" is not OPAQUE, MASK or BLEND"},
        {"alpha_modes.gltf", "\"alphaCutoff\": 0.6", "\"alphaCutoff\": -0.5", "material 1: alphaCutoff -0.5 is negative"},
        {"texture_transform.gltf", "\"scale\": [", "\"scale\": [0.5], \"unused\": [",
         "material 0: emissiveTexture: KHR_texture_transform.scale is not 2 finite numbers"},
        {"texture_transform.gltf", "\"texCoord\": 1,", "\"texCoord\": -1,",
         /* Refused by the raw JSON pass (host/scene/raw_json.c) before the material is read. */
         "material 3: emissiveTexture.extensions.KHR_texture_transform.texCoord -1 is negative"},
        {"clearcoat.gltf", "\"clearcoatTexture\"", "\"clearcoatTexture\": {\"texCoord\": 0}, \"unused\"",
         "material 0: clearcoatTexture has no texture index"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        gb_scene *s = NULL;
        gb_status st = load_variant(cases[i].file, cases[i].from, cases[i].to, &s);
        if (st != GB_GLTF || !strstr(gb_log_last_error(), cases[i].message))
            fail_msg("%s with %s: %s: \"%s\", expected \"%s\"", cases[i].file, cases[i].to, gb_status_name(st),
                     gb_log_last_error(), cases[i].message);
        assert_null(s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gltf_alpha_modes),
        cmocka_unit_test(test_gltf_texture_transform_maps),
        cmocka_unit_test(test_gltf_texture_transform_render),
        cmocka_unit_test(test_gltf_vertex_colors),
        cmocka_unit_test(test_gltf_clearcoat),
        cmocka_unit_test(test_gltf_rejects_bad_material_features),
        cmocka_unit_test(test_alpha_mask_camera_rays_pt),
        cmocka_unit_test(test_alpha_mask_shadow_rays_pt),
        cmocka_unit_test(test_alpha_mask_continuation_rays_pt),
        cmocka_unit_test(test_alpha_mask_emitter_light_samples),
        cmocka_unit_test(test_alpha_mask_vertex_color_alpha),
        cmocka_unit_test(test_alpha_opaque_ignores_alpha),
        cmocka_unit_test(test_alpha_blend_camera_rays_pt),
        cmocka_unit_test(test_alpha_blend_shadow_rays_pt),
        cmocka_unit_test(test_vertex_colors_tint_base_color),
        cmocka_unit_test(test_clearcoat_furnace_pt),
        cmocka_unit_test(test_alpha_mask_camera_rays_gbgi),
        cmocka_unit_test(test_alpha_mask_shadow_rays_gbgi),
        cmocka_unit_test(test_alpha_mask_gbgi_matches_pt),
        cmocka_unit_test(test_alpha_blend_camera_rays_gbgi),
        cmocka_unit_test(test_alpha_blend_shadow_rays_gbgi),
        cmocka_unit_test(test_clearcoat_furnace_gbgi),
    };
#ifdef GB_TEST_DEVICE
    return cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
#else
    return cmocka_run_group_tests(tests, NULL, NULL);
#endif
}
