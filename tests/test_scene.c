/* SPDX-License-Identifier: MIT */
/* glTF loader tests: every supported feature on the small scenes of scenes/test/ (written by
 * tools/make_test_scenes.py), every malformed input of scenes/bad/ against the status and
 * message listed in scenes/bad/EXPECTED.txt, the built-in Cornell box, and allocation failure
 * at every allocation of a textured load. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <setjmp.h>
#include <cmocka.h>

#include <unistd.h>

#include "stb_image_write.h"

#include "core/alloc.h"
#include "core/log.h"
#include "scene/environment.h"
#include "scene/scene.h"
#include "support/scene_files.h"

#define path_of gb_test_scene_path

static char g_log[65536];

/* Loads scenes/<sub>/<file> with opts and the log captured into g_log. */
static gb_status load_opts(const char *sub, const char *file, const gb_scene_opts *opts,
                           gb_scene **out)
{
    char path[4096];
    path_of(path, sizeof path, sub, file);
    return gb_test_load_logged(path, opts, out, g_log, sizeof g_log);
}

static gb_status load(const char *sub, const char *file, gb_scene **out)
{
    return load_opts(sub, file, NULL, out);
}

/* A table file of scenes/<sub>/, opened for next_row(). */
static FILE *open_table(const char *sub, const char *file)
{
    char path[4096];
    path_of(path, sizeof path, sub, file);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    return f;
}

/* The next row of a table file (scenes/bad/EXPECTED.txt, scenes/test/WARNINGS.txt: n columns
 * separated by TABs, '#' starts a comment line) in col; 0 at the end of the file. */
static int next_row(FILE *f, char *line, int size, char **col, int n)
{
    while (fgets(line, size, f)) {
        if (line[0] == '#' || line[0] == '\n')
            continue;
        line[strcspn(line, "\r\n")] = '\0';
        col[0] = line;
        for (int k = 1; k < n; k++) {
            col[k] = strchr(col[k - 1], '\t');
            assert_non_null(col[k]);
            *col[k]++ = '\0';
        }
        return 1;
    }
    return 0;
}

static gb_scene *load_ok(const char *sub, const char *file)
{
    gb_scene *s = NULL;
    gb_status st = load(sub, file, &s);
    if (st != GB_OK)
        fail_msg("%s: %s: %s", file, gb_status_name(st), gb_log_last_error());
    assert_non_null(s);
    return s;
}

#define NEAR(a, b, tol) assert_true(fabs((double)(a) - (double)(b)) <= (tol))
#define V3(p, x, y, z)                                                                          \
    do {                                                                                        \
        NEAR((p)[0], x, 1e-5);                                                                  \
        NEAR((p)[1], y, 1e-5);                                                                  \
        NEAR((p)[2], z, 1e-5);                                                                  \
    } while (0)

/* Every triangle's shading normals agree with its geometric (counter-clockwise) normal. */
static void assert_normals_match_winding(const gb_scene *s)
{
    for (uint32_t t = 0; t < s->num_triangles; t++) {
        const uint32_t *i = s->indices + 3 * t;
        const float *a = s->positions + 3 * i[0], *b = s->positions + 3 * i[1],
                    *c = s->positions + 3 * i[2];
        float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        float e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                      e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; k++) {
            const float *sn = s->normals + 3 * i[k];
            NEAR(sn[0] * sn[0] + sn[1] * sn[1] + sn[2] * sn[2], 1.0, 1e-5);
            assert_true(sn[0] * n[0] + sn[1] * n[1] + sn[2] * n[2] > 0.0f);
        }
    }
}

/* The quad scenes: one unit quad in z = 0, emissive material 0. */
static void check_quad(const char *file)
{
    gb_scene *s = load_ok("test", file);
    assert_int_equal(s->num_triangles, 2);
    assert_true(s->num_vertices == 4 || s->num_vertices == 6);
    V3(s->bounds_min, 0, 0, 0);
    V3(s->bounds_max, 1, 1, 0);
    assert_int_equal(s->tri_material[0], 0);
    V3(s->materials[0].emissive, 1, 1, 1);
    assert_normals_match_winding(s);
    for (uint32_t v = 0; v < s->num_vertices; v++)
        V3(s->normals + 3 * v, 0, 0, 1);
    /* No camera node: one camera framing the bounds from +Z. */
    assert_int_equal(s->num_cameras, 1);
    V3(s->cameras[0].forward, 0, 0, -1);
    V3(s->cameras[0].up, 0, 1, 0);
    assert_true(s->cameras[0].origin[2] > 1.0f);
    NEAR(s->cameras[0].origin[0], 0.5, 1e-5);
    NEAR(s->cameras[0].yfov, 40.0 * M_PI / 180.0, 1e-4);
    gb_scene_free(s);
}

static void test_gltf_index_u8_external_buffer(void **st) { (void)st; check_quad("quad_u8.gltf"); }
static void test_gltf_index_u16_data_uri(void **st) { (void)st; check_quad("quad_u16.gltf"); }
static void test_gltf_index_u32_glb(void **st) { (void)st; check_quad("quad_u32.glb"); }

static void test_gltf_non_indexed_flat_normals(void **st)
{
    (void)st;
    check_quad("quad_noindex.gltf");
    gb_scene *s = load_ok("test", "quad_noindex.gltf");
    /* TEXCOORD_0 carried through: the first triangle is quad vertices 0, 1, 2. */
    NEAR(s->uvs[2], 1.0, 1e-6);
    NEAR(s->uvs[3], 0.0, 1e-6);
    gb_scene_free(s);
}

static int find_vertex(const gb_scene *s, float x, float y, float z)
{
    for (uint32_t v = 0; v < s->num_vertices; v++) {
        const float *p = s->positions + 3 * v;
        if (fabsf(p[0] - x) < 1e-5f && fabsf(p[1] - y) < 1e-5f && fabsf(p[2] - z) < 1e-5f)
            return (int)v;
    }
    return -1;
}

static void test_gltf_hierarchy_matrix_trs_mirror_instancing(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "hierarchy.gltf");
    assert_int_equal(s->num_triangles, 6); /* one mesh, three instances */
    /* matrix parent (×2, +10 x) ∘ TRS child (+1 y): (1,0,0) → (12, 2, 0). */
    int v = find_vertex(s, 12, 2, 0);
    assert_true(v >= 0);
    V3(s->normals + 3 * v, 0, 0, 1);
    assert_true(find_vertex(s, 12, 4, 0) >= 0); /* (1,1,0) */
    /* Mirrored instance: (1,0,0) → (-1, 0, -5), winding reversed so normals still agree. */
    v = find_vertex(s, -1, 0, -5);
    assert_true(v >= 0);
    V3(s->normals + 3 * v, 0, 0, 1);
    /* Rotated 90° about +Y: (1,0,0) → (0,0,4), normal +Z → +X. */
    v = find_vertex(s, 0, 0, 4);
    assert_true(v >= 0);
    V3(s->normals + 3 * v, 1, 0, 0);
    assert_normals_match_winding(s);
    gb_scene_free(s);
}

/* Primitives that share one vertex set (the suite's displaced sphere: 552 primitives with index
 * lists of their own over one 51,894-vertex POSITION accessor, no NORMAL, so flat-shaded: three
 * vertices per triangle; plus the room's 4 primitives with normals, 24 vertices): every
 * triangle is there, each vertex set is checked once (checking it once per primitive took
 * 0.4 s of a 0.55 s render). */
static void test_gltf_primitives_share_vertices(void **st)
{
    (void)st;
    gb_scene *s = load_ok("suite", "mesh_100k.glb");
    assert_int_equal(s->num_triangles, 101580);
    assert_int_equal(s->num_vertices, 3 * (101580 - 12) + 24);
    for (uint32_t i = 0; i < 3 * s->num_triangles; i++)
        assert_true(s->indices[i] < s->num_vertices);
    assert_normals_match_winding(s);
    gb_scene_free(s);
    /* Two primitives over one POSITION/NORMAL/TEXCOORD_0 set in two nodes: 4 vertices per node,
     * not per primitive, and each triangle on its node's copy. */
    s = load_ok("test", "shared_vertices.gltf");
    assert_int_equal(s->num_triangles, 4);
    assert_int_equal(s->num_vertices, 8);
    for (uint32_t t = 0; t < 4; t++) {
        float z = s->positions[3 * s->indices[3 * t] + 2];
        for (int k = 1; k < 3; k++)
            NEAR(s->positions[3 * s->indices[3 * t + k] + 2], z, 0.0);
    }
    assert_true(find_vertex(s, 1, 1, -3) >= 0);
    assert_normals_match_winding(s);
    gb_scene_free(s);
}

static float srgb(float c)
{
    return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f);
}

static void check_texel(const gb_texture *t, int x, int y, const int rgba[4], int is_srgb)
{
    const float *p = t->rgba + 4 * ((size_t)y * (size_t)t->width + (size_t)x);
    for (int k = 0; k < 4; k++) {
        float want = (float)rgba[k] / 255.0f;
        if (is_srgb && k < 3)
            want = srgb(want);
        NEAR(p[k], want, 1e-6);
    }
}

static void test_gltf_textures_srgb_linear_and_samplers(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "textured.gltf");
    const gb_material *m = &s->materials[0];
    assert_int_equal(s->num_textures, 4); /* (texture, colour space) pairs */
    assert_true(m->base_color_tex >= 0 && m->metal_rough_tex >= 0 && m->emissive_tex >= 0 &&
                m->normal_tex >= 0);
    assert_int_not_equal(m->base_color_tex, m->metal_rough_tex);
    NEAR(m->normal_scale, 0.5, 1e-6);
    static const int px00[4] = {128, 64, 255, 255}, px10[4] = {0, 255, 0, 255},
                     px01[4] = {255, 0, 0, 128}, px11[4] = {10, 20, 30, 40};
    const gb_texture *bc = &s->textures[m->base_color_tex], *mr = &s->textures[m->metal_rough_tex];
    assert_int_equal(bc->width, 2);
    assert_int_equal(bc->height, 2);
    /* Row 0 is the top row of the image. baseColor through the sRGB curve, alpha linear. */
    check_texel(bc, 0, 0, px00, 1);
    check_texel(bc, 1, 0, px10, 1);
    check_texel(bc, 0, 1, px01, 1);
    check_texel(bc, 1, 1, px11, 1);
    NEAR(bc->rgba[0], 0.2158605, 1e-6); /* sRGB 128/255, exact curve */
    /* The same image as linear data. */
    check_texel(mr, 0, 0, px00, 0);
    check_texel(mr, 1, 1, px11, 0);
    check_texel(&s->textures[m->emissive_tex], 1, 1, px11, 1);
    check_texel(&s->textures[m->normal_tex], 1, 1, px11, 0);
    /* Sampler 0: clamp / mirror / nearest; sampler 1: defaults (repeat) and linear. */
    assert_int_equal(bc->wrap_s, GB_WRAP_CLAMP);
    assert_int_equal(bc->wrap_t, GB_WRAP_MIRROR);
    assert_int_equal(bc->nearest, 1);
    const gb_texture *em = &s->textures[m->emissive_tex];
    assert_int_equal(em->wrap_s, GB_WRAP_REPEAT);
    assert_int_equal(em->wrap_t, GB_WRAP_REPEAT);
    assert_int_equal(em->nearest, 0);
    gb_scene_free(s);

    /* The same PNG embedded through a bufferView of a GLB. */
    s = load_ok("test", "textured.glb");
    assert_int_equal(s->num_textures, 1);
    check_texel(&s->textures[0], 0, 0, px00, 1);
    check_texel(&s->textures[0], 1, 1, px11, 1);
    gb_scene_free(s);
}

/* An image in its own file beside the scene: the test writes the PNG (with libstb) and a copy
 * of textured.gltf that refers to it instead of embedding it. */
static void test_gltf_external_image_file(void **st)
{
    (void)st;
    char dir[] = "/tmp/gbgi_scene_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char png[512], gltf[512], src[4096];
    snprintf(png, sizeof png, "%s/img.png", dir);
    snprintf(gltf, sizeof gltf, "%s/scene.gltf", dir);
    const unsigned char px[16] = {128, 64, 255, 255, 0, 255, 0, 255,
                                  255, 0, 0, 128, 10, 20, 30, 40};
    assert_true(stbi_write_png(png, 2, 2, 4, px, 8) != 0);
    path_of(src, sizeof src, "test", "textured.gltf");
    FILE *f = fopen(src, "rb");
    assert_non_null(f);
    static char text[1 << 16], out[1 << 16];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    char *uri = strstr(text, "data:image/png;base64,");
    assert_non_null(uri);
    char *end = strchr(uri, '"');
    assert_non_null(end);
    snprintf(out, sizeof out, "%.*simg.png%s", (int)(uri - text), text, end);
    f = fopen(gltf, "wb");
    assert_non_null(f);
    fputs(out, f);
    fclose(f);
    gb_scene *s = NULL;
    gb_status got = gb_scene_load(gltf, NULL, &s);
    remove(png);
    remove(gltf);
    rmdir(dir);
    assert_int_equal(got, GB_OK);
    const gb_material *m = &s->materials[0];
    static const int px00[4] = {128, 64, 255, 255}, px11[4] = {10, 20, 30, 40};
    check_texel(&s->textures[m->base_color_tex], 0, 0, px00, 1);
    check_texel(&s->textures[m->metal_rough_tex], 1, 1, px11, 0);
    gb_scene_free(s);
}

static void test_gltf_16bit_png_and_quantized_attributes(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "quantized.gltf");
    assert_int_equal(s->num_triangles, 4);
    V3(s->bounds_max, 1, 1, 0); /* u16 POSITION, not normalized (KHR_mesh_quantization) */
    /* Normalized u16 and u8 TEXCOORD_0 at quad vertex 3 of each primitive. */
    NEAR(s->uvs[2 * 5 + 1], 32768.0 / 65535.0, 1e-6); /* flat: vertices per triangle */
    NEAR(s->uvs[2 * 11 + 1], 51.0 / 255.0, 1e-6);
    NEAR(s->uvs[2 * 2 + 0], 1.0, 0.0);
    const gb_texture *t = &s->textures[s->materials[0].base_color_tex];
    NEAR(t->rgba[0], srgb(32768.0f / 65535.0f), 1e-6);
    NEAR(t->rgba[1], 1.0, 1e-6);
    NEAR(t->rgba[2], 0.0, 0.0);
    NEAR(t->rgba[3], 1.0, 0.0);
    gb_scene_free(s);
}

static void test_gltf_cameras_in_node_order_and_extras(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "cameras.gltf");
    assert_int_equal(s->num_cameras, 2);
    const gb_camera *c = &s->cameras[0]; /* node 1, although the scene lists node 2 first */
    V3(c->origin, 1, 2, 3);
    V3(c->forward, -1, 0, 0); /* -Z rotated 90° about +Y */
    V3(c->up, 0, 1, 0);
    V3(c->right, 0, 0, -1);
    NEAR(c->yfov, 0.7, 1e-6);
    NEAR(c->aspect, 1.5, 1e-6);
    c = &s->cameras[1];
    V3(c->origin, 0, 0, 4);
    V3(c->forward, 0, 0, -1);
    V3(c->right, 1, 0, 0);
    NEAR(c->yfov, 0.5, 1e-6);
    NEAR(c->aspect, 0.0, 0.0);
    assert_int_equal(s->width, 320);
    assert_int_equal(s->height, 240);
    assert_int_equal(s->max_depth, 7);
    gb_scene_free(s);
}

static void test_gltf_punctual_lights(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "lights.gltf");
    assert_int_equal(s->num_lights, 3);
    assert_null(strstr(g_log, "no emitter")); /* lights count as emitters */
    const gb_light *l = &s->lights[0];
    assert_int_equal(l->type, GB_LIGHT_POINT);
    V3(l->position, 1, 2, 3);
    V3(l->intensity, 8, 4, 2);
    l = &s->lights[1];
    assert_int_equal(l->type, GB_LIGHT_SPOT);
    V3(l->position, 0, 5, 0);
    V3(l->direction, 0, -1, 0);
    V3(l->intensity, 2, 2, 2);
    NEAR(l->inner_cone_cos, cos(0.2), 1e-6);
    NEAR(l->outer_cone_cos, cos(0.6), 1e-6);
    l = &s->lights[2];
    assert_int_equal(l->type, GB_LIGHT_DIRECTIONAL);
    V3(l->direction, -1, 0, 0);
    V3(l->intensity, 1.5, 1.5, 3);
    gb_scene_free(s);
}

/* lights.gltf gives candela and lux (5464 cd = 8 W/sr × 683 lm/W), lights_radiometric.gltf the
 * same lights in W/sr and W/m² with scenes[0].extras.light_units "radiometric": both load to the
 * figures above. gb_scene_opts.light_units overrides the file either way. */
static void test_gltf_light_units(void **st)
{
    (void)st;
    static const double want[3][3] = {{8, 4, 2}, {2, 2, 2}, {1.5, 1.5, 3}};
    static const struct {
        const char *file;
        gb_light_units units;
        double scale;
    } cases[] = {
        {"lights_radiometric.gltf", GB_LIGHT_UNITS_FILE, 1.0},
        {"lights.gltf", GB_LIGHT_UNITS_PHOTOMETRIC, 1.0},
        {"lights.gltf", GB_LIGHT_UNITS_RADIOMETRIC, GB_LUMENS_PER_WATT},
        {"lights_radiometric.gltf", GB_LIGHT_UNITS_PHOTOMETRIC, 1.0 / GB_LUMENS_PER_WATT},
        {"lights_radiometric.gltf", GB_LIGHT_UNITS_RADIOMETRIC, 1.0},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        gb_scene_opts o = {cases[c].units};
        gb_scene *s = NULL;
        assert_int_equal(load_opts("test", cases[c].file, &o, &s), GB_OK);
        assert_int_equal(s->num_lights, 3);
        for (int l = 0; l < 3; l++)
            for (int k = 0; k < 3; k++) {
                double w = want[l][k] * cases[c].scale;
                if (fabs(s->lights[l].intensity[k] - w) > 1e-6 * w)
                    fail_msg("%s (units %d): light %d channel %d: %g, want %g", cases[c].file,
                             (int)cases[c].units, l, k, (double)s->lights[l].intensity[k], w);
            }
        gb_scene_free(s);
    }
    gb_scene *s = NULL;
    gb_scene_opts bad = {7};
    assert_int_equal(load_opts("test", "lights.gltf", &bad, &s), GB_USAGE);
    assert_null(s);
}

/* Integers written as 0.0, 3e0, 0.06e2, -0 and 1.28E+2 (valid glTF, which tinygltf alone would
 * drop: the node would lose its mesh) load as the plain quad, from a .gltf and from a GLB. */
static void test_gltf_integers_as_decimals(void **st)
{
    (void)st;
    check_quad("integers_as_decimals.gltf");
    check_quad("integers_as_decimals.glb");
}

/* Every file listed in scenes/test/WARNINGS.txt breaks a "must" of glTF 2.0 that three.js and
 * Blender read anyway: it loads, with its warning, and renders what the file means. */
static void test_gltf_lenient_inputs_warn(void **st)
{
    (void)st;
    char line[1024];
    FILE *f = open_table("test", "WARNINGS.txt");
    int checked = 0;
    char *col[2];
    while (next_row(f, line, sizeof line, col, 2)) {
        const char *file = col[0], *sub = col[1];
        gb_scene *s = NULL;
        gb_status got = load("test", file, &s);
        if (got != GB_OK)
            fail_msg("%s: %s \"%s\"", file, gb_status_name(got), gb_log_last_error());
        if (!strstr(g_log, sub))
            fail_msg("%s: warning \"%s\" missing from: %s", file, sub, g_log);
        assert_int_equal(s->num_triangles, 2);
        if (!strcmp(file, "matrix_and_trs.gltf")) /* the matrix wins: x + 2, not + 5 */
            NEAR(s->bounds_min[0], 2.0, 1e-6);
        if (!strcmp(file, "matrix_shear.gltf")) /* rendered as written: (1,1) goes to (1.5,1) */
            NEAR(s->bounds_max[0], 1.5, 1e-6);
        if (!strcmp(file, "view_offset_unaligned.gltf") || !strcmp(file, "attribute_unaligned.gltf"))
            for (uint32_t v = 0; v < s->num_vertices; v++) { /* the quad's UVs are its x, y */
                NEAR(s->uvs[2 * v], s->positions[3 * v], 1e-6);
                NEAR(s->uvs[2 * v + 1], s->positions[3 * v + 1], 1e-6);
            }
        gb_scene_free(s);
        checked++;
    }
    fclose(f);
    assert_true(checked >= 6);
}

static void test_gltf_material_extensions(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "materials.gltf");
    assert_int_equal(s->num_materials, 2); /* material 0 and the appended default */
    const gb_material *m = &s->materials[0];
    V3(m->base_color, 0.2, 0.4, 0.6);
    NEAR(m->metallic, 0.25, 1e-6);
    NEAR(m->roughness, 0.75, 1e-6);
    V3(m->emissive, 4, 2, 1); /* emissiveFactor × emissiveStrength */
    NEAR(m->specular, 0.3, 1e-6);
    V3(m->specular_color, 0.9, 0.8, 0.7);
    NEAR(m->transmission, 0.6, 1e-6);
    NEAR(m->ior, 1.33, 1e-6);
    assert_int_equal(m->flags, GB_MAT_DOUBLE_SIDED | GB_MAT_VOLUME);
    assert_int_equal(m->base_color_tex, -1);
    const gb_material *d = &s->materials[1];
    V3(d->base_color, 0.8, 0.8, 0.8);
    NEAR(d->metallic, 0.0, 0.0);
    NEAR(d->roughness, 1.0, 0.0);
    NEAR(d->ior, 1.5, 1e-6);
    V3(d->emissive, 0, 0, 0);
    assert_int_equal(d->flags, 0);
    assert_int_equal(s->tri_material[0], 0);
    assert_int_equal(s->tri_material[2], 1);
    assert_non_null(strstr(g_log, "extension EXT_unknown_thing is not supported"));
    gb_scene_free(s);
}

static void test_gltf_strip_fan_points(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "strip_fan.gltf");
    assert_int_equal(s->num_triangles, 4);
    assert_normals_match_winding(s);
    for (uint32_t v = 0; v < s->num_vertices; v++)
        V3(s->normals + 3 * v, 0, 0, 1);
    assert_non_null(strstr(g_log, "skipped 1 point or line primitive"));
    gb_scene_free(s);
}

static void test_gltf_zero_normal_degenerate_no_emitter(void **st)
{
    (void)st;
    gb_scene *s = load_ok("test", "fixups.gltf");
    assert_int_equal(s->num_triangles, 2);
    V3(s->normals + 3, 0, 0, 1); /* vertex 1 had a zero normal: now the face normal */
    assert_non_null(strstr(g_log, "dropped 1 degenerate triangle"));
    assert_non_null(strstr(g_log, "1 vertex normal of zero length replaced"));
    assert_non_null(strstr(g_log, "no emitter"));
    gb_scene_free(s);
}

/* scenes/outdoor/boxes.gltf names its sky in scenes[0].extras: the loader resolves the map
 * against the scene's folder, keeps the rotation, says nothing about a missing emitter, and
 * the map it names loads (128 × 64, the sun brighter than any sky texel). */
static void test_gltf_environment_extras(void **st)
{
    (void)st;
    gb_scene *s = load_ok("outdoor", "boxes.gltf");
    assert_true((s->env_extras.set & GB_ENV_SET_MAP) && (s->env_extras.set & GB_ENV_SET_ROTATE));
    assert_false(s->env_extras.set & (GB_ENV_SET_COLOR | GB_ENV_SET_STRENGTH));
    char want[4096];
    path_of(want, sizeof want, "outdoor", "sky.hdr");
    assert_string_equal(s->env_extras.map, want);
    assert_true(s->env_extras.rotate_deg == 200.0f);
    assert_null(s->env);
    assert_null(strstr(g_log, "no emitter"));
    assert_int_equal(gb_environment_load(&s->env_extras, &s->env), GB_OK);
    assert_int_equal(s->env->width, 128);
    assert_int_equal(s->env->height, 64);
    float peak = 0.0f;
    for (size_t i = 0; i < 3u * 128u * 64u; i++)
        peak = fmaxf(peak, s->env->rgb[i]);
    assert_true(peak > 50.0f);
    gb_scene_free(s); /* frees the environment too */
}

static void test_cornell_builtin(void **st)
{
    (void)st;
    gb_scene *s = NULL;
    assert_int_equal(gb_scene_cornell(&s), GB_OK);
    assert_int_equal(s->num_triangles, 32);
    NEAR(s->bounds_min[0], 0.0, 1e-6);
    NEAR(s->bounds_min[1], 0.0, 1e-6);
    NEAR(s->bounds_min[2], 0.0, 1e-6);
    NEAR(s->bounds_max[0], 0.556, 1e-6);
    NEAR(s->bounds_max[1], 0.5488, 1e-6);
    NEAR(s->bounds_max[2], 0.5592, 1e-6);
    assert_int_equal(s->num_lights, 0);
    int emitters = 0;
    for (uint32_t t = 0; t < s->num_triangles; t++) {
        const gb_material *m = &s->materials[s->tri_material[t]];
        assert_true(m->specular == 0.0f && m->metallic == 0.0f && m->roughness == 1.0f);
        const float *n = s->normals + 3 * s->indices[3 * t];
        if (m->emissive[0] > 0.0f) {
            emitters++;
            V3(m->emissive, 17, 12, 4);
            V3(n, 0, -1, 0); /* emits downward */
        }
        /* Room walls face the room's centre; everything else faces away from its block. */
        const float *p = s->positions + 3 * s->indices[3 * t];
        float ctr[3] = {0.278f, 0.2744f, 0.2796f};
        float d = (ctr[0] - p[0]) * n[0] + (ctr[1] - p[1]) * n[1] + (ctr[2] - p[2]) * n[2];
        if (t < 10 || m->emissive[0] > 0.0f)
            assert_true(d > 0.0f);
    }
    assert_int_equal(emitters, 2);
    assert_normals_match_winding(s);
    assert_int_equal(s->num_cameras, 1);
    V3(s->cameras[0].origin, 0.278, 0.273, -0.8);
    V3(s->cameras[0].forward, 0, 0, 1);
    V3(s->cameras[0].up, 0, 1, 0);
    NEAR(s->cameras[0].yfov * 180.0 / M_PI, 39.3077, 1e-3);
    gb_scene_free(s);
}

/* scenes/cornell/cornell.gltf (written from cornell.c's table) is the built-in box: same
 * triangles in the same winding, same materials, same camera. */
static void test_cornell_gltf_matches_builtin(void **st)
{
    (void)st;
    gb_scene *a = NULL;
    assert_int_equal(gb_scene_cornell(&a), GB_OK);
    gb_scene *b = load_ok("cornell", "cornell.gltf");
    assert_int_equal(b->num_triangles, a->num_triangles);
    for (int k = 0; k < 3; k++) {
        NEAR(b->bounds_min[k], a->bounds_min[k], 1e-6);
        NEAR(b->bounds_max[k], a->bounds_max[k], 1e-6);
    }
    for (uint32_t t = 0; t < b->num_triangles; t++) {
        int found = 0;
        for (uint32_t u = 0; u < a->num_triangles && !found; u++) {
            int same = 1;
            for (int v = 0; v < 3 && same; v++) {
                const float *p = b->positions + 3 * b->indices[3 * t + v];
                const float *q = a->positions + 3 * a->indices[3 * u + v];
                for (int k = 0; k < 3; k++)
                    same &= fabsf(p[k] - q[k]) < 1e-6f;
            }
            if (!same)
                continue;
            const gb_material *ma = &a->materials[a->tri_material[u]];
            const gb_material *mb = &b->materials[b->tri_material[t]];
            for (int k = 0; k < 3; k++) {
                NEAR(mb->base_color[k], ma->base_color[k], 1e-6);
                NEAR(mb->emissive[k], ma->emissive[k], 1e-5);
            }
            NEAR(mb->specular, ma->specular, 0.0);
            NEAR(mb->roughness, ma->roughness, 0.0);
            NEAR(mb->metallic, ma->metallic, 0.0);
            found = 1;
        }
        assert_true(found);
    }
    const gb_camera *ca = &a->cameras[0], *cb = &b->cameras[0];
    for (int k = 0; k < 3; k++) {
        NEAR(cb->origin[k], ca->origin[k], 1e-6);
        NEAR(cb->forward[k], ca->forward[k], 1e-6);
        NEAR(cb->up[k], ca->up[k], 1e-6);
        NEAR(cb->right[k], ca->right[k], 1e-6);
    }
    NEAR(cb->yfov, ca->yfov, 1e-6);
    assert_int_equal(b->width, 256);
    gb_scene_free(a);
    gb_scene_free(b);
}

/* Every file listed in scenes/bad/EXPECTED.txt fails with its status and message. */
static void test_gltf_rejects_bad_inputs(void **st)
{
    (void)st;
    char line[1024];
    FILE *f = open_table("bad", "EXPECTED.txt");
    int checked = 0;
    char *col[3];
    while (next_row(f, line, sizeof line, col, 3)) {
        const char *file = col[0], *status = col[1], *sub = col[2];
        gb_scene *s = (gb_scene *)&checked; /* must be reset to NULL */
        gb_status got = load("bad", file, &s);
        if (strcmp(gb_status_name(got), status) != 0 || !strstr(gb_log_last_error(), sub))
            fail_msg("%s: want %s \"%s\", got %s \"%s\"", file, status, sub, gb_status_name(got),
                     gb_log_last_error());
        assert_null(s);
        checked++;
    }
    fclose(f);
    assert_true(checked >= 30);
}

/* Allocation failure at every allocation of a load ends in GB_NOMEM, no leak (asan). Each
 * scene covers other arrays: textures, cameras, lights, materials, GLB, fix-ups, the JSON and
 * GLB rewritten for integers written as decimals. */
static void test_gltf_fault_injection(void **st)
{
    (void)st;
    static const char *const files[] = {"textured.gltf", "cameras.gltf", "lights.gltf",
                                         "materials.gltf", "quad_u32.glb", "fixups.gltf",
                                         "hierarchy.gltf", "integers_as_decimals.glb"};
    gb_log_set_level(GB_LOG_ERROR);
    FILE *null = fopen("/dev/null", "w");
    gb_log_set_stream(null);
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        char path[4096];
        path_of(path, sizeof path, "test", files[f]);
        long before = gb_fault_count();
        gb_scene *s = NULL;
        assert_int_equal(gb_scene_load(path, NULL, &s), GB_OK);
        gb_scene_free(s);
        long n = gb_fault_count() - before;
        assert_true(n > 5);
        for (long k = 1; k <= n; k++) {
            gb_fault_set(k);
            gb_status got = gb_scene_load(path, NULL, &s);
            gb_fault_set(0);
            if (got != GB_NOMEM)
                fail_msg("%s: allocation %ld of %ld: got %s", files[f], k, n,
                         gb_status_name(got));
            assert_null(s);
        }
    }
    for (long k = 1; k <= 12; k++) {
        gb_scene *s = NULL;
        gb_fault_set(k);
        gb_status got = gb_scene_cornell(&s);
        gb_fault_set(0);
        assert_true(got == GB_NOMEM || got == GB_OK);
        assert_true((got == GB_OK) == (s != NULL));
        gb_scene_free(s);
    }
    gb_log_set_stream(NULL);
    gb_log_set_level(GB_LOG_INFO);
    fclose(null);
}

static void test_gltf_load_memory_and_free_null(void **st)
{
    (void)st;
    gb_scene_free(NULL);
    char path[4096];
    path_of(path, sizeof path, "test", "quad_u32.glb");
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static unsigned char buf[8192];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    gb_scene *s = NULL;
    assert_int_equal(gb_scene_load_memory("mem.glb", buf, n, NULL, NULL, &s), GB_OK);
    assert_int_equal(s->num_triangles, 2);
    assert_string_equal(s->path, "mem.glb");
    gb_scene_free(s);
    /* Every truncation of a valid GLB fails cleanly. */
    gb_log_set_level(GB_LOG_ERROR);
    FILE *null = fopen("/dev/null", "w");
    gb_log_set_stream(null);
    for (size_t len = 0; len < n; len += 7) {
        s = NULL;
        assert_int_not_equal(gb_scene_load_memory("cut.glb", buf, len, NULL, NULL, &s), GB_OK);
        assert_null(s);
    }
    gb_log_set_stream(NULL);
    gb_log_set_level(GB_LOG_INFO);
    fclose(null);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gltf_index_u8_external_buffer),
        cmocka_unit_test(test_gltf_index_u16_data_uri),
        cmocka_unit_test(test_gltf_index_u32_glb),
        cmocka_unit_test(test_gltf_non_indexed_flat_normals),
        cmocka_unit_test(test_gltf_hierarchy_matrix_trs_mirror_instancing),
        cmocka_unit_test(test_gltf_primitives_share_vertices),
        cmocka_unit_test(test_gltf_textures_srgb_linear_and_samplers),
        cmocka_unit_test(test_gltf_external_image_file),
        cmocka_unit_test(test_gltf_16bit_png_and_quantized_attributes),
        cmocka_unit_test(test_gltf_cameras_in_node_order_and_extras),
        cmocka_unit_test(test_gltf_punctual_lights),
        cmocka_unit_test(test_gltf_light_units),
        cmocka_unit_test(test_gltf_integers_as_decimals),
        cmocka_unit_test(test_gltf_lenient_inputs_warn),
        cmocka_unit_test(test_gltf_material_extensions),
        cmocka_unit_test(test_gltf_strip_fan_points),
        cmocka_unit_test(test_gltf_zero_normal_degenerate_no_emitter),
        cmocka_unit_test(test_gltf_environment_extras),
        cmocka_unit_test(test_cornell_builtin),
        cmocka_unit_test(test_cornell_gltf_matches_builtin),
        cmocka_unit_test(test_gltf_rejects_bad_inputs),
        cmocka_unit_test(test_gltf_fault_injection),
        cmocka_unit_test(test_gltf_load_memory_and_free_null),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
