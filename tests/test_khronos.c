/* SPDX-License-Identifier: MIT */
/* Scenes this project did not write: the Khronos glTF-Sample-Models in scenes/khronos/
 * (glTF-Embedded variants, unmodified; licences in scenes/khronos/LICENSES.md). Each loads with
 * the geometry the model describes, or is refused with the reason recorded below. None of them
 * has a light or an emissive material, so a few are rendered (pt) under a point light placed at
 * the camera by the test: the image must be finite and not black. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <setjmp.h>
#include <cmocka.h>

#include "core/alloc.h"
#include "core/log.h"
#include "image/film.h"
#include "scene/scene.h"
#include "support/scene_files.h"
#include "trace/render.h"
#include "trace/tracer.h"

static char g_log[16384];

/* Loads scenes/khronos/<file> with the log captured into g_log. */
static gb_status load(const char *file, gb_scene **out)
{
    char path[4096];
    gb_test_scene_path(path, sizeof path, "khronos", file);
    return gb_test_load_logged(path, NULL, out, g_log, sizeof g_log);
}

/* What each model is expected to give. Loaded: its triangle count after flattening (every
 * instance), its world bounds, and a warning the loader must give about what it ignores.
 * Refused: the status and a substring of the message. */
typedef struct khronos_case {
    const char *file;
    gb_status status;
    const char *message; /* refused: the reason; loaded: a warning that must be logged, or NULL */
    uint32_t triangles;
    float lo[3], hi[3];
    int render; /* 1: rendered under a test light */
} khronos_case;

static const khronos_case k_cases[] = {
    /* The smallest assets: one triangle, indexed or not. */
    {"Triangle.gltf", GB_OK, NULL, 1, {0, 0, 0}, {1, 1, 0}, 0},
    {"TriangleWithoutIndices.gltf", GB_OK, NULL, 1, {0, 0, 0}, {1, 1, 0}, 0},
    /* Animation is ignored: the triangle in its rest pose. */
    {"AnimatedTriangle.gltf", GB_OK, NULL, 1, {0, 0, 0}, {1, 1, 0}, 0},
    /* One mesh in two nodes, the second moved by x + 1. */
    {"SimpleMeshes.gltf", GB_OK, NULL, 2, {0, 0, 0}, {2, 1, 0}, 1},
    /* "scene": 1 selects the quad of the second scene, not the first scene's triangle. */
    {"MultipleScenes.gltf", GB_OK, NULL, 2, {0, 0, 0}, {1, 1, 0}, 0},
    /* Morph targets and skins are ignored with a warning (base geometry, bind pose). */
    {"SimpleMorph.gltf", GB_OK, "morph targets are ignored", 1, {0, 0, 0}, {1, 0.5f, 0}, 0},
    {"SimpleSkin.gltf", GB_OK, "skinning is ignored", 8, {-0.5f, 0, 0}, {0.5f, 2, 0}, 0},
    /* A unit cube under a matrix node (-90° about x), red; with a texture; with COLOR_0. */
    {"Box.gltf", GB_OK, NULL, 12, {-0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, 0.5f}, 1},
    {"BoxTextured.gltf", GB_OK, NULL, 12, {-0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, 0.5f}, 1},
    {"BoxVertexColors.gltf", GB_OK, NULL, 12, {0, 0, 0}, {1, 1, 1}, 1},
    /* Refused: sparse accessors are not implemented. */
    {"SimpleSparseAccessor.gltf", GB_GLTF,
     "mesh 0 primitive 0: POSITION accessor 1: sparse accessors are not supported", 0, {0}, {0}, 0},
    /* Refused: its second camera is orthographic, which gbgi does not render. */
    {"Cameras.gltf", GB_GLTF, "camera 1 (node 2): orthographic cameras are unsupported", 0, {0}, {0},
     0},
};

/* pt at 8 spp, 24 x 24, direct light only, under a point light of 1 W/sr at the camera. */
static void render_lit(gb_scene *s, const char *file)
{
    gb_light *l = gb_realloc(s->lights, (s->num_lights + 1) * sizeof *l);
    assert_non_null(l);
    s->lights = l;
    gb_light *p = &l[s->num_lights++];
    memset(p, 0, sizeof *p);
    p->type = GB_LIGHT_POINT;
    memcpy(p->position, s->cameras[0].origin, sizeof p->position);
    p->intensity[0] = p->intensity[1] = p->intensity[2] = 1.0f;
    gb_tracer *tr = NULL;
    assert_int_equal(gb_tracer_create(s, &tr), GB_OK);
    const gb_render_opts o = {.width = 24, .height = 24, .spp = 8, .max_depth = 2, .threads = 2,
                              .seed = 1, .quiet = 1};
    gb_film film;
    assert_int_equal(gb_film_init(&film, o.width, o.height), GB_OK);
    gb_render_stats st;
    assert_int_equal(gb_pt_render(tr, &o, &film, &st), GB_OK);
    assert_int_equal(st.nonfinite, 0);
    double sum = 0.0;
    size_t lit = 0, n = (size_t)o.width * o.height;
    for (size_t i = 0; i < 3 * n; i++) {
        double v = film.sum[i] / film.spp;
        assert_true(isfinite(v) && v >= 0.0);
        sum += v;
        lit += v > 0.0;
    }
    printf("%s: mean %.5f, %zu of %zu values lit\n", file, sum / (3.0 * n), lit, 3 * n);
    assert_true(sum > 0.0);
    assert_true(lit >= n / 10); /* the model covers a good part of the frame */
    gb_film_cleanup(&film);
    gb_tracer_destroy(tr);
}

static void test_khronos_samples_load_or_are_refused(void **state)
{
    (void)state;
    for (size_t c = 0; c < sizeof k_cases / sizeof k_cases[0]; c++) {
        const khronos_case *k = &k_cases[c];
        gb_scene *s = NULL;
        gb_status got = load(k->file, &s);
        if (got != k->status)
            fail_msg("%s: want %s, got %s \"%s\"", k->file, gb_status_name(k->status),
                     gb_status_name(got), gb_log_last_error());
        if (got != GB_OK) {
            if (!strstr(gb_log_last_error(), k->message))
                fail_msg("%s: want \"%s\", got \"%s\"", k->file, k->message, gb_log_last_error());
            assert_null(s);
            continue;
        }
        if (k->message && !strstr(g_log, k->message))
            fail_msg("%s: warning \"%s\" missing from: %s", k->file, k->message, g_log);
        if (s->num_triangles != k->triangles)
            fail_msg("%s: %u triangles, want %u", k->file, s->num_triangles, k->triangles);
        for (int a = 0; a < 3; a++)
            if (fabsf(s->bounds_min[a] - k->lo[a]) > 1e-5f || fabsf(s->bounds_max[a] - k->hi[a]) > 1e-5f)
                fail_msg("%s: bounds axis %d [%g, %g], want [%g, %g]", k->file, a, (double)s->bounds_min[a],
                         (double)s->bounds_max[a], (double)k->lo[a], (double)k->hi[a]);
        if (k->render)
            render_lit(s, k->file);
        gb_scene_free(s);
    }
}

/* What the loader makes of the materials: Box's red factor, BoxTextured's PNG decoded to the
 * 211 x 211 image with its REPEAT sampler, the default material where a model has none. */
static void test_khronos_materials(void **state)
{
    (void)state;
    gb_scene *s = NULL;
    assert_int_equal(load("Box.gltf", &s), GB_OK);
    assert_true(fabsf(s->materials[s->tri_material[0]].base_color[0] - 0.8f) < 1e-6f);
    assert_true(s->materials[s->tri_material[0]].base_color[1] == 0.0f);
    gb_scene_free(s);
    assert_int_equal(load("BoxTextured.gltf", &s), GB_OK);
    assert_int_equal(s->num_textures, 1);
    assert_int_equal(s->textures[0].width, 211);
    assert_int_equal(s->textures[0].height, 211);
    assert_int_equal(s->textures[0].wrap_s, GB_WRAP_REPEAT);
    assert_int_equal(s->materials[s->tri_material[0]].base_color_tex, 0);
    gb_scene_free(s);
    assert_int_equal(load("Triangle.gltf", &s), GB_OK);
    assert_true(fabsf(s->materials[s->tri_material[0]].base_color[0] - 0.8f) < 1e-6f);
    gb_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_khronos_samples_load_or_are_refused),
        cmocka_unit_test(test_khronos_materials),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
