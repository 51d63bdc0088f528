/* SPDX-License-Identifier: MIT */
#include "support/scene_build.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "scene/environment.h"

static void *xrealloc(void *p, size_t n)
{
    void *q = realloc(p, n ? n : 1);
    if (!q)
        abort();
    return q;
}

gb_scene *gb_sb_new(void)
{
    gb_scene *s = calloc(1, sizeof *s);
    if (!s)
        abort();
    s->path = strdup("<test scene>");
    return s;
}

void gb_sb_free(gb_scene *s)
{
    if (!s)
        return;
    free(s->path);
    free(s->positions);
    free(s->normals);
    for (uint32_t i = 0; i < s->num_textures; i++)
        free(s->textures[i].rgba);
    free(s->textures);
    free(s->uvs);
    free(s->uvs1);
    free(s->colors);
    free(s->tex_maps);
    free(s->indices);
    free(s->tri_material);
    free(s->materials);
    free(s->lights);
    free(s->cameras);
    gb_environment_free(s->env);
    free(s);
}

void gb_sb_environment(gb_scene *s, int w, int h, const float *rgb, const float *color, float strength,
                       float rotate_deg)
{
    gb_env_settings e;
    memset(&e, 0, sizeof e);
    if (w == 0) {
        memcpy(e.color, color, sizeof e.color);
        e.set |= GB_ENV_SET_COLOR;
    } else {
        strcpy(e.map, "<test map>");
        e.set |= GB_ENV_SET_MAP;
    }
    e.strength = strength;
    e.rotate_deg = rotate_deg;
    e.set |= GB_ENV_SET_STRENGTH | GB_ENV_SET_ROTATE;
    gb_environment_free(s->env);
    s->env = NULL;
    if (gb_environment_create("<test map>", w, h, rgb, &e, &s->env) != GB_OK)
        abort();
}

float *gb_sb_sky_texels(int w, int h)
{
    float *rgb = malloc(sizeof(float) * 3 * (size_t)w * (size_t)h);
    if (!rgb)
        abort();
    const double pi = 3.14159265358979323846;
    const double sun_s = 0.6, sun_elev = 35.0 * pi / 180.0, sun_r = 1.2 * pi / h;
    const double sx = cos(sun_elev) * cos(2.0 * pi * (sun_s - 0.5)), sy = sin(sun_elev),
                 sz = cos(sun_elev) * sin(2.0 * pi * (sun_s - 0.5));
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            double s = (i + 0.5) / w, t = (j + 0.5) / h, theta = pi * t, phi = 2.0 * pi * (s - 0.5);
            double dx = sin(theta) * cos(phi), dy = cos(theta), dz = sin(theta) * sin(phi);
            float *p = &rgb[3 * ((size_t)j * w + i)];
            if (dy > 0.0) {
                int quad = (int)(4.0 * s) & 3;
                static const float tint[4][3] = {{1.0f, 0.9f, 0.8f}, {0.8f, 1.0f, 0.9f}, {0.9f, 0.8f, 1.0f},
                                                 {1.0f, 1.0f, 0.7f}};
                p[0] = (float)(0.2 + 0.8 * dy) * tint[quad][0];
                p[1] = (float)(0.35 + 0.65 * dy) * tint[quad][1];
                p[2] = (float)(0.8 + 0.2 * dy) * tint[quad][2];
            } else {
                p[0] = 0.12f;
                p[1] = 0.09f;
                p[2] = 0.06f;
            }
            double c = dx * sx + dy * sy + dz * sz;
            if (c > cos(sun_r)) {
                p[0] += 100.0f;
                p[1] += 90.0f;
                p[2] += 75.0f;
            }
        }
    return rgb;
}

gb_material gb_sb_lambert(float r, float g, float b, float le_r, float le_g, float le_b, int double_sided)
{
    gb_material m;
    memset(&m, 0, sizeof m);
    m.base_color[0] = r;
    m.base_color[1] = g;
    m.base_color[2] = b;
    m.metallic = 0.0f;
    m.roughness = 1.0f;
    m.emissive[0] = le_r;
    m.emissive[1] = le_g;
    m.emissive[2] = le_b;
    m.specular_color[0] = m.specular_color[1] = m.specular_color[2] = 1.0f;
    m.specular = 0.0f;
    m.ior = 1.5f;
    m.flags = double_sided ? GB_MAT_DOUBLE_SIDED : 0u;
    m.base_color_tex = m.metal_rough_tex = m.emissive_tex = m.normal_tex = -1;
    m.normal_scale = 1.0f;
    m.base_alpha = 1.0f;
    m.alpha_cutoff = 0.5f;
    m.clearcoat_tex = m.clearcoat_rough_tex = -1;
    return m;
}

uint32_t gb_sb_add_material(gb_scene *s, gb_material m)
{
    s->materials = xrealloc(s->materials, (s->num_materials + 1) * sizeof m);
    s->materials[s->num_materials] = m;
    return s->num_materials++;
}

static uint32_t add_vertex(gb_scene *s, const float *p, const float *n)
{
    uint32_t i = s->num_vertices++;
    s->positions = xrealloc(s->positions, 3 * sizeof(float) * s->num_vertices);
    s->normals = xrealloc(s->normals, 3 * sizeof(float) * s->num_vertices);
    s->uvs = xrealloc(s->uvs, 2 * sizeof(float) * s->num_vertices);
    memcpy(&s->positions[3 * i], p, 3 * sizeof(float));
    memcpy(&s->normals[3 * i], n, 3 * sizeof(float));
    s->uvs[2 * i] = s->uvs[2 * i + 1] = 0.0f;
    return i;
}

static void add_tri_idx(gb_scene *s, uint32_t a, uint32_t b, uint32_t c, uint32_t mat)
{
    uint32_t t = s->num_triangles++;
    s->indices = xrealloc(s->indices, 3 * sizeof(uint32_t) * s->num_triangles);
    s->tri_material = xrealloc(s->tri_material, sizeof(uint32_t) * s->num_triangles);
    s->indices[3 * t] = a;
    s->indices[3 * t + 1] = b;
    s->indices[3 * t + 2] = c;
    s->tri_material[t] = mat;
}

void gb_sb_triangle(gb_scene *s, const float *p0, const float *p1, const float *p2, uint32_t mat)
{
    float e1[3], e2[3], n[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = p1[k] - p0[k];
        e2[k] = p2[k] - p0[k];
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++)
        n[k] = l > 0.0f ? n[k] / l : (k == 2);
    uint32_t a = add_vertex(s, p0, n), b = add_vertex(s, p1, n), c = add_vertex(s, p2, n);
    add_tri_idx(s, a, b, c, mat);
}

void gb_sb_quad(gb_scene *s, const float *p0, const float *p1, const float *p2, const float *p3, uint32_t mat)
{
    gb_sb_triangle(s, p0, p1, p2, mat);
    gb_sb_triangle(s, p0, p2, p3, mat);
}

void gb_sb_quad_uv(gb_scene *s, const float *p0, const float *p1, const float *p2, const float *p3,
                   const float *uv, uint32_t mat)
{
    static const int corner[6] = {0, 1, 2, 0, 2, 3};
    uint32_t first = s->num_vertices;
    gb_sb_quad(s, p0, p1, p2, p3, mat);
    for (int k = 0; k < 6; k++) {
        s->uvs[2 * (first + (uint32_t)k)] = uv[2 * corner[k]];
        s->uvs[2 * (first + (uint32_t)k) + 1] = uv[2 * corner[k] + 1];
    }
}

int gb_sb_add_texture(gb_scene *s, int w, int h, const float *rgba, int nearest, uint32_t wrap)
{
    s->textures = xrealloc(s->textures, (s->num_textures + 1) * sizeof(gb_texture));
    gb_texture *t = &s->textures[s->num_textures];
    memset(t, 0, sizeof *t);
    t->width = w;
    t->height = h;
    t->rgba = xrealloc(NULL, 4 * sizeof(float) * (size_t)w * (size_t)h);
    memcpy(t->rgba, rgba, 4 * sizeof(float) * (size_t)w * (size_t)h);
    t->wrap_s = t->wrap_t = wrap;
    t->nearest = nearest ? 1u : 0u;
    return (int)s->num_textures++;
}

static void norm3(float *v)
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    v[0] /= l;
    v[1] /= l;
    v[2] /= l;
}

static void sphere_tri(gb_scene *s, const float *c, float r, const float *a, const float *b, const float *d,
                       int level, uint32_t mat, int inward, int smooth)
{
    if (level == 0 && !smooth) {
        float p0[3], p1[3], p2[3];
        for (int k = 0; k < 3; k++) {
            p0[k] = c[k] + r * a[k];
            p1[k] = c[k] + r * b[k];
            p2[k] = c[k] + r * d[k];
        }
        if (inward)
            gb_sb_triangle(s, p0, p2, p1, mat);
        else
            gb_sb_triangle(s, p0, p1, p2, mat);
        return;
    }
    if (level == 0) {
        const float *v[3] = {a, b, d};
        uint32_t id[3];
        for (int i = 0; i < 3; i++) {
            float p[3], n[3];
            for (int k = 0; k < 3; k++) {
                n[k] = inward ? -v[i][k] : v[i][k];
                p[k] = c[k] + r * v[i][k];
            }
            id[i] = add_vertex(s, p, n);
        }
        if (inward)
            add_tri_idx(s, id[0], id[2], id[1], mat);
        else
            add_tri_idx(s, id[0], id[1], id[2], mat);
        return;
    }
    float ab[3], bd[3], da[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = a[k] + b[k];
        bd[k] = b[k] + d[k];
        da[k] = d[k] + a[k];
    }
    norm3(ab);
    norm3(bd);
    norm3(da);
    sphere_tri(s, c, r, a, ab, da, level - 1, mat, inward, smooth);
    sphere_tri(s, c, r, ab, b, bd, level - 1, mat, inward, smooth);
    sphere_tri(s, c, r, da, bd, d, level - 1, mat, inward, smooth);
    sphere_tri(s, c, r, ab, bd, da, level - 1, mat, inward, smooth);
}

void gb_sb_icosphere(gb_scene *s, const float *center, float radius, int level, uint32_t mat, int inward, int smooth)
{
    const float t = (1.0f + sqrtf(5.0f)) / 2.0f;
    float v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                      {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    static const int f[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (int i = 0; i < 12; i++)
        norm3(v[i]);
    for (int i = 0; i < 20; i++)
        sphere_tri(s, center, radius, v[f[i][0]], v[f[i][1]], v[f[i][2]], level, mat, inward, smooth);
}

void gb_sb_camera(gb_scene *s, const float *origin, const float *forward, const float *up, float yfov)
{
    s->cameras = xrealloc(s->cameras, (s->num_cameras + 1) * sizeof(gb_camera));
    gb_camera *c = &s->cameras[s->num_cameras++];
    memset(c, 0, sizeof *c);
    float f[3] = {forward[0], forward[1], forward[2]};
    norm3(f);
    float r[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
    norm3(r);
    float u[3] = {r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]};
    memcpy(c->origin, origin, sizeof c->origin);
    memcpy(c->forward, f, sizeof f);
    memcpy(c->right, r, sizeof r);
    memcpy(c->up, u, sizeof u);
    c->yfov = yfov;
}

void gb_sb_point_light(gb_scene *s, const float *pos, float r, float g, float b)
{
    s->lights = xrealloc(s->lights, (s->num_lights + 1) * sizeof(gb_light));
    gb_light *l = &s->lights[s->num_lights++];
    memset(l, 0, sizeof *l);
    l->type = GB_LIGHT_POINT;
    memcpy(l->position, pos, sizeof l->position);
    l->intensity[0] = r;
    l->intensity[1] = g;
    l->intensity[2] = b;
    l->direction[2] = -1.0f;
}

void gb_sb_directional_light(gb_scene *s, const float *dir, float r, float g, float b)
{
    s->lights = xrealloc(s->lights, (s->num_lights + 1) * sizeof(gb_light));
    gb_light *l = &s->lights[s->num_lights++];
    memset(l, 0, sizeof *l);
    l->type = GB_LIGHT_DIRECTIONAL;
    float d[3] = {dir[0], dir[1], dir[2]};
    norm3(d);
    memcpy(l->direction, d, sizeof d);
    l->intensity[0] = r;
    l->intensity[1] = g;
    l->intensity[2] = b;
}

void gb_sb_finish(gb_scene *s)
{
    for (int k = 0; k < 3; k++) {
        s->bounds_min[k] = INFINITY;
        s->bounds_max[k] = -INFINITY;
    }
    for (uint32_t i = 0; i < s->num_vertices; i++)
        for (int k = 0; k < 3; k++) {
            s->bounds_min[k] = fminf(s->bounds_min[k], s->positions[3 * i + k]);
            s->bounds_max[k] = fmaxf(s->bounds_max[k], s->positions[3 * i + k]);
        }
}

void gb_sb_box_inward(gb_scene *s, float half, uint32_t mat)
{
    for (int axis = 0; axis < 3; axis++)
        for (int side = -1; side <= 1; side += 2) {
            int u = (axis + 1) % 3, v = (axis + 2) % 3;
            float q[4][3];
            const float cu[4] = {-1, 1, 1, -1}, cv[4] = {-1, -1, 1, 1};
            for (int i = 0; i < 4; i++) {
                q[i][axis] = side * half;
                q[i][u] = cu[i] * half;
                q[i][v] = cv[i] * half;
            }
            /* (q1-q0)×(q2-q0) points along +axis for this corner order; inward is -side. */
            if (side > 0)
                gb_sb_quad(s, q[0], q[3], q[2], q[1], mat);
            else
                gb_sb_quad(s, q[0], q[1], q[2], q[3], mat);
        }
}

gb_scene *gb_sb_light_square_scene(void)
{
    gb_scene *s = gb_sb_new();
    uint32_t light_m = gb_sb_add_material(s, gb_sb_lambert(0, 0, 0, 4, 2, 1, 0));
    const float l0[3] = {-0.4f, -0.3f, -2}, l1[3] = {0.5f, -0.35f, -2.3f}, l2[3] = {0.45f, 0.4f, -2.1f},
                l3[3] = {-0.35f, 0.3f, -1.9f};
    gb_sb_quad(s, l0, l1, l2, l3, light_m);
    const float cam[3] = {0, 0, 0}, fwd[3] = {0, 0, -1}, up[3] = {0, 1, 0};
    gb_sb_camera(s, cam, fwd, up, 0.6f);
    gb_sb_finish(s);
    return s;
}

gb_scene *gb_sb_sky_plane_scene(float r, float g, float b)
{
    gb_scene *s = gb_sb_new();
    uint32_t m = gb_sb_add_material(s, gb_sb_lambert(r, g, b, 0, 0, 0, 0));
    const float f0[3] = {-1000, 0, -1000}, f1[3] = {-1000, 0, 1000}, f2[3] = {1000, 0, 1000}, f3[3] = {1000, 0, -1000};
    gb_sb_quad(s, f0, f1, f2, f3, m);
    const float cam[3] = {0.3f, 1.0f, -0.2f}, fwd[3] = {0, -1, 0}, up[3] = {0, 0, -1};
    gb_sb_camera(s, cam, fwd, up, 1.0f);
    gb_sb_finish(s);
    return s;
}

void gb_sb_env_irradiance_up(const struct gb_environment *env, double *E)
{
    const int nt = 1500, np = 3000;
    const double pi = 3.14159265358979323846;
    E[0] = E[1] = E[2] = 0.0;
    for (int it = 0; it < nt; it++) {
        double th = 0.5 * pi * (it + 0.5) / nt, w = cos(th) * sin(th) * (0.5 * pi / nt) * (2.0 * pi / np);
        for (int ip = 0; ip < np; ip++) {
            double ph = 2.0 * pi * (ip + 0.5) / np;
            gb_vec3 d = gb_v3((float)(sin(th) * cos(ph)), (float)cos(th), (float)(sin(th) * sin(ph)));
            gb_vec3 l = gb_environment_eval(env, d);
            E[0] += l.x * w;
            E[1] += l.y * w;
            E[2] += l.z * w;
        }
    }
}
