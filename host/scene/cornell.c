/* SPDX-License-Identifier: MIT */
/* The built-in Cornell box.
 *
 * Geometry and camera: the measured "Cornell Box Data" published by the Cornell University
 * Program of Computer Graphics (https://www.graphics.cornell.edu/online/box/data.html), in
 * millimetres there: room 0..556 x 0..548.8 x 0..559.2, the short and tall blocks, the light
 * 343..213 x 332..227 under the ceiling, camera at (278, 273, -800) looking along +z with +y up,
 * focal length 0.035 m and a 0.025 m square film (vertical fov = 2·atan(12.5/35) ≈ 39.3°).
 * Every quad is listed in the data's own vertex order, which is counter-clockwise seen from
 * the side that faces into the room (and out of the blocks), so the light's front face (the
 * only one that emits: DESIGN §2) faces −y.
 *
 * Units: converted to metres (×0.001), as glTF scenes are. The light is lowered by 0.1 mm below
 * the ceiling (548.7 mm) so that the two coplanar surfaces never compete for the same hit.
 *
 * Materials: the RGB reflectances commonly used for this scene (Mitsuba's and Bitterli's
 * "cornell-box": white (0.725, 0.71, 0.68), red (0.63, 0.065, 0.05), green (0.14, 0.45, 0.091)),
 * pure Lambert (specular 0 per DESIGN §2, metallic 0, roughness 1); the light has radiance
 * (17, 12, 4) and a 0.78 grey reflectance (Mitsuba's). The image size and max depth are left
 * to the renderer (width = height = max_depth = 0). */
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "scene/scene_internal.h"

enum { MAT_WHITE, MAT_RED, MAT_GREEN, MAT_LIGHT, MAT_COUNT };

typedef struct quad {
    int mat;
    float v[4][3]; /* millimetres */
} quad;

static const quad k_quads[] = {
    /* floor */
    {MAT_WHITE, {{552.8f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 559.2f}, {549.6f, 0.0f, 559.2f}}},
    /* ceiling */
    {MAT_WHITE, {{556.0f, 548.8f, 0.0f}, {556.0f, 548.8f, 559.2f}, {0.0f, 548.8f, 559.2f}, {0.0f, 548.8f, 0.0f}}},
    /* back wall */
    {MAT_WHITE, {{549.6f, 0.0f, 559.2f}, {0.0f, 0.0f, 559.2f}, {0.0f, 548.8f, 559.2f}, {556.0f, 548.8f, 559.2f}}},
    /* right wall (green, x = 0) */
    {MAT_GREEN, {{0.0f, 0.0f, 559.2f}, {0.0f, 0.0f, 0.0f}, {0.0f, 548.8f, 0.0f}, {0.0f, 548.8f, 559.2f}}},
    /* left wall (red) */
    {MAT_RED, {{552.8f, 0.0f, 0.0f}, {549.6f, 0.0f, 559.2f}, {556.0f, 548.8f, 559.2f}, {556.0f, 548.8f, 0.0f}}},
    /* short block */
    {MAT_WHITE, {{130.0f, 165.0f, 65.0f}, {82.0f, 165.0f, 225.0f}, {240.0f, 165.0f, 272.0f}, {290.0f, 165.0f, 114.0f}}},
    {MAT_WHITE, {{290.0f, 0.0f, 114.0f}, {290.0f, 165.0f, 114.0f}, {240.0f, 165.0f, 272.0f}, {240.0f, 0.0f, 272.0f}}},
    {MAT_WHITE, {{130.0f, 0.0f, 65.0f}, {130.0f, 165.0f, 65.0f}, {290.0f, 165.0f, 114.0f}, {290.0f, 0.0f, 114.0f}}},
    {MAT_WHITE, {{82.0f, 0.0f, 225.0f}, {82.0f, 165.0f, 225.0f}, {130.0f, 165.0f, 65.0f}, {130.0f, 0.0f, 65.0f}}},
    {MAT_WHITE, {{240.0f, 0.0f, 272.0f}, {240.0f, 165.0f, 272.0f}, {82.0f, 165.0f, 225.0f}, {82.0f, 0.0f, 225.0f}}},
    /* tall block */
    {MAT_WHITE, {{423.0f, 330.0f, 247.0f}, {265.0f, 330.0f, 296.0f}, {314.0f, 330.0f, 456.0f}, {472.0f, 330.0f, 406.0f}}},
    {MAT_WHITE, {{423.0f, 0.0f, 247.0f}, {423.0f, 330.0f, 247.0f}, {472.0f, 330.0f, 406.0f}, {472.0f, 0.0f, 406.0f}}},
    {MAT_WHITE, {{472.0f, 0.0f, 406.0f}, {472.0f, 330.0f, 406.0f}, {314.0f, 330.0f, 456.0f}, {314.0f, 0.0f, 456.0f}}},
    {MAT_WHITE, {{314.0f, 0.0f, 456.0f}, {314.0f, 330.0f, 456.0f}, {265.0f, 330.0f, 296.0f}, {265.0f, 0.0f, 296.0f}}},
    {MAT_WHITE, {{265.0f, 0.0f, 296.0f}, {265.0f, 330.0f, 296.0f}, {423.0f, 330.0f, 247.0f}, {423.0f, 0.0f, 247.0f}}},
    /* light, 0.1 mm below the ceiling */
    {MAT_LIGHT, {{343.0f, 548.7f, 227.0f}, {343.0f, 548.7f, 332.0f}, {213.0f, 548.7f, 332.0f}, {213.0f, 548.7f, 227.0f}}},
};

#define NUM_QUADS (sizeof k_quads / sizeof k_quads[0])

static gb_material lambert(float r, float g, float b)
{
    gb_material m;
    memset(&m, 0, sizeof m);
    m.base_color[0] = r;
    m.base_color[1] = g;
    m.base_color[2] = b;
    m.metallic = 0.0f;
    m.roughness = 1.0f;
    m.specular_color[0] = m.specular_color[1] = m.specular_color[2] = 1.0f;
    m.specular = 0.0f; /* pure Lambert (DESIGN §2) */
    m.ior = 1.5f;
    m.base_color_tex = m.metal_rough_tex = m.emissive_tex = m.normal_tex = -1;
    m.normal_scale = 1.0f;
    m.base_alpha = 1.0f;
    m.alpha_cutoff = 0.5f;
    m.clearcoat_tex = m.clearcoat_rough_tex = -1;
    return m;
}

gb_status gb_scene_cornell(gb_scene **out)
{
    static const char *const name = "<builtin:cornell>";
    *out = NULL;
    gb_status st;
    gb_scene *s = gb_scene_alloc(name);
    if (!s)
        return gb_errorf(GB_NOMEM, "%s: out of memory", name);
    s->num_vertices = 4 * NUM_QUADS;
    s->num_triangles = 2 * NUM_QUADS;
    s->num_materials = MAT_COUNT;
    s->num_cameras = 1;
    s->positions = gb_malloc_array(3 * (size_t)s->num_vertices, sizeof(float));
    s->normals = gb_malloc_array(3 * (size_t)s->num_vertices, sizeof(float));
    s->uvs = gb_calloc(2 * (size_t)s->num_vertices, sizeof(float));
    s->indices = gb_malloc_array(3 * (size_t)s->num_triangles, sizeof(uint32_t));
    s->tri_material = gb_malloc_array(s->num_triangles, sizeof(uint32_t));
    s->materials = gb_malloc_array(MAT_COUNT, sizeof(gb_material));
    s->cameras = gb_calloc(1, sizeof(gb_camera));
    if (!s->positions || !s->normals || !s->uvs || !s->indices || !s->tri_material ||
        !s->materials || !s->cameras) {
        st = gb_errorf(GB_NOMEM, "%s: out of memory", name);
        goto fail_scene;
    }

    s->materials[MAT_WHITE] = lambert(0.725f, 0.71f, 0.68f);
    s->materials[MAT_RED] = lambert(0.63f, 0.065f, 0.05f);
    s->materials[MAT_GREEN] = lambert(0.14f, 0.45f, 0.091f);
    s->materials[MAT_LIGHT] = lambert(0.78f, 0.78f, 0.78f);
    s->materials[MAT_LIGHT].emissive[0] = 17.0f;
    s->materials[MAT_LIGHT].emissive[1] = 12.0f;
    s->materials[MAT_LIGHT].emissive[2] = 4.0f;

    for (uint32_t q = 0; q < NUM_QUADS; q++) {
        const quad *qd = &k_quads[q];
        float *p = s->positions + 12 * (size_t)q;
        for (int v = 0; v < 4; v++)
            for (int k = 0; k < 3; k++)
                p[3 * v + k] = qd->v[v][k] * 0.001f;
        /* Flat normal of the quad (its vertices are coplanar in the data). */
        double e1[3], e2[3], n[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = (double)qd->v[1][k] - qd->v[0][k];
            e2[k] = (double)qd->v[2][k] - qd->v[0][k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int v = 0; v < 4; v++)
            for (int k = 0; k < 3; k++)
                s->normals[12 * (size_t)q + 3 * v + k] = (float)(n[k] / l);
        uint32_t b = 4 * q, *t = s->indices + 6 * (size_t)q;
        t[0] = b;
        t[1] = b + 1;
        t[2] = b + 2;
        t[3] = b;
        t[4] = b + 2;
        t[5] = b + 3;
        s->tri_material[2 * q] = s->tri_material[2 * q + 1] = (uint32_t)qd->mat;
    }

    gb_camera *c = &s->cameras[0];
    c->origin[0] = 0.278f;
    c->origin[1] = 0.273f;
    c->origin[2] = -0.800f;
    c->forward[2] = 1.0f;
    c->up[1] = 1.0f;
    c->right[0] = -1.0f; /* forward × up: x = 0 (the green wall) is on the right */
    c->yfov = 2.0f * atanf(0.0125f / 0.035f);
    c->aspect = 0.0f;

    st = gb_scene_finish(s, name);
    if (st)
        goto fail_scene;
    *out = s;
    return GB_OK;

fail_scene:
    gb_scene_free(s);
    return st;
}
