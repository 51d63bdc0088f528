/* SPDX-License-Identifier: MIT */
/* Geometry checks on a flattened scene, shared by the glTF loader and the built-in scenes. */
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "scene/scene_internal.h"

static void face_normal(const float *p, const uint32_t *t, double n[3])
{
    const float *a = p + 3 * (size_t)t[0], *b = p + 3 * (size_t)t[1], *c = p + 3 * (size_t)t[2];
    double e1[3] = {(double)b[0] - a[0], (double)b[1] - a[1], (double)b[2] - a[2]};
    double e2[3] = {(double)c[0] - a[0], (double)c[1] - a[1], (double)c[2] - a[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

static gb_status check_coords(gb_scene *s, const char *name)
{
    for (uint32_t v = 0; v < s->num_vertices; v++) {
        const float *p = s->positions + 3 * (size_t)v;
        for (int k = 0; k < 3; k++) {
            if (!isfinite(p[k]))
                return gb_errorf(GB_GLTF, "%s: vertex %u: position is not finite", name, v);
            if (fabsf(p[k]) > GB_SCENE_MAX_COORD)
                return gb_errorf(GB_GLTF,
                                 "%s: vertex %u: coordinate %g beyond %g (outside the range the "
                                 "voxel keys can represent)",
                                 name, v, (double)p[k], (double)GB_SCENE_MAX_COORD);
        }
    }
    return GB_OK;
}

static void drop_degenerate(gb_scene *s, const char *name)
{
    uint32_t kept = 0, dropped = 0;
    for (uint32_t t = 0; t < s->num_triangles; t++) {
        const uint32_t *tri = s->indices + 3 * (size_t)t;
        double n[3];
        face_normal(s->positions, tri, n);
        /* Only exactly zero area is dropped: tiny triangles are legitimate (DESIGN hard cases). */
        int degenerate = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] ||
                         (n[0] == 0.0 && n[1] == 0.0 && n[2] == 0.0);
        if (degenerate) {
            dropped++;
            continue;
        }
        if (kept != t) {
            memmove(s->indices + 3 * (size_t)kept, tri, 3 * sizeof *tri);
            s->tri_material[kept] = s->tri_material[t];
        }
        kept++;
    }
    if (dropped)
        gb_warnf("%s: dropped %u degenerate triangle%s (zero area)", name, dropped,
                 dropped == 1 ? "" : "s");
    s->num_triangles = kept;
}

static gb_status fix_normals(gb_scene *s, const char *name)
{
    uint8_t *bad = gb_calloc(s->num_vertices ? s->num_vertices : 1, 1);
    if (!bad)
        return gb_errorf(GB_NOMEM, "%s: out of memory checking normals", name);
    /* Only vertices that a kept triangle uses count toward the warning: the vertices of
     * dropped degenerate triangles have no normal to speak of. */
    for (size_t i = 0; i < 3 * (size_t)s->num_triangles; i++)
        bad[s->indices[i]] = 3;
    uint32_t nbad = 0;
    for (uint32_t v = 0; v < s->num_vertices; v++) {
        float *n = s->normals + 3 * (size_t)v;
        double l2 = (double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2];
        int used = bad[v] == 3;
        bad[v] = 0;
        if (!(l2 > 1e-24) || !isfinite(l2)) {
            bad[v] = 1;
            nbad += used;
        } else {
            double inv = 1.0 / sqrt(l2);
            for (int k = 0; k < 3; k++)
                n[k] = (float)(n[k] * inv);
        }
    }
    {
        /* Each bad vertex takes the face normal of the first triangle that uses it. */
        for (uint32_t t = 0; t < s->num_triangles; t++) {
            const uint32_t *tri = s->indices + 3 * (size_t)t;
            if (!bad[tri[0]] && !bad[tri[1]] && !bad[tri[2]])
                continue;
            double fn[3];
            face_normal(s->positions, tri, fn);
            double l = sqrt(fn[0] * fn[0] + fn[1] * fn[1] + fn[2] * fn[2]);
            for (int k = 0; k < 3; k++) {
                if (bad[tri[k]] == 1 && l > 0.0 && isfinite(l)) {
                    float *n = s->normals + 3 * (size_t)tri[k];
                    n[0] = (float)(fn[0] / l);
                    n[1] = (float)(fn[1] / l);
                    n[2] = (float)(fn[2] / l);
                    bad[tri[k]] = 2;
                }
            }
        }
        for (uint32_t v = 0; v < s->num_vertices; v++) {
            if (bad[v] == 1) { /* used by no triangle: any unit vector will do */
                float *n = s->normals + 3 * (size_t)v;
                n[0] = 0.0f;
                n[1] = 0.0f;
                n[2] = 1.0f;
            }
        }
        if (nbad)
            gb_warnf("%s: %u vertex normal%s of zero length replaced by the face normal", name,
                     nbad, nbad == 1 ? "" : "s");
    }
    gb_free(bad);
    return GB_OK;
}

static void compute_bounds(gb_scene *s)
{
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < 3 * (size_t)s->num_triangles; i++) {
        const float *p = s->positions + 3 * (size_t)s->indices[i];
        for (int k = 0; k < 3; k++) {
            lo[k] = fminf(lo[k], p[k]);
            hi[k] = fmaxf(hi[k], p[k]);
        }
    }
    memcpy(s->bounds_min, lo, sizeof lo);
    memcpy(s->bounds_max, hi, sizeof hi);
}

/* DESIGN §2: with no camera node, frame the bounding box from +Z. The camera sits on the +Z
 * side of the box centre at the distance where the bounding sphere fits the vertical field of
 * view of 40 degrees (pbrt's and Blender's default lenses are close to this). */
static gb_status synth_camera(gb_scene *s, const char *name)
{
    s->cameras = gb_calloc(1, sizeof *s->cameras);
    if (!s->cameras)
        return gb_errorf(GB_NOMEM, "%s: out of memory", name);
    s->num_cameras = 1;
    gb_camera *c = &s->cameras[0];
    float ctr[3], r2 = 0.0f;
    for (int k = 0; k < 3; k++) {
        ctr[k] = 0.5f * (s->bounds_min[k] + s->bounds_max[k]);
        float h = 0.5f * (s->bounds_max[k] - s->bounds_min[k]);
        r2 += h * h;
    }
    float r = sqrtf(r2) > 0.0f ? sqrtf(r2) : 1.0f;
    c->yfov = 40.0f * 3.14159265358979f / 180.0f;
    float d = r / sinf(0.5f * c->yfov);
    c->origin[0] = ctr[0];
    c->origin[1] = ctr[1];
    c->origin[2] = ctr[2] + d;
    c->right[0] = 1.0f;
    c->up[1] = 1.0f;
    c->forward[2] = -1.0f;
    c->aspect = 0.0f;
    gb_infof("%s: no camera in the scene; framing the bounds from +Z", name);
    return GB_OK;
}

static void warn_no_emitter(const gb_scene *s, const char *name)
{
    if (s->num_lights > 0 || (s->env_extras.set & (GB_ENV_SET_MAP | GB_ENV_SET_COLOR)))
        return;
    for (uint32_t t = 0; t < s->num_triangles; t++) {
        const gb_material *m = &s->materials[s->tri_material[t]];
        if (m->emissive[0] > 0.0f || m->emissive[1] > 0.0f || m->emissive[2] > 0.0f)
            return;
    }
    gb_warnf("%s: the scene has no emitter (no emissive material, no punctual light, no environment "
             "in its extras): the image will be black unless --env or --env-color lights it",
             name);
}

gb_status gb_scene_finish(gb_scene *s, const char *name)
{
    gb_status st = check_coords(s, name);
    if (st)
        return st;
    drop_degenerate(s, name);
    if (s->num_triangles == 0)
        return gb_errorf(GB_GLTF, "%s: empty scene: no triangles to render", name);
    st = fix_normals(s, name);
    if (st)
        return st;
    compute_bounds(s);
    if (s->num_cameras == 0) {
        st = synth_camera(s, name);
        if (st)
            return st;
    }
    warn_no_emitter(s, name);
    return GB_OK;
}
