/* SPDX-License-Identifier: MIT */
#include "trace/lights.h"

#include <math.h>

#include "common/sampling.h"
#include "scene/environment.h"
#include "trace/shade.h"

static uint32_t pick_emitter(const gb_tracer *tr, float u)
{
    /* Largest i with cdf[i] <= u (binary search over the cdf). */
    uint32_t lo = 0, hi = tr->num_emitters;
    while (hi - lo > 1) {
        uint32_t mid = (lo + hi) / 2;
        if (tr->emitter_cdf[mid] <= u)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

int gb_light_sample_draw(const gb_tracer *tr, gb_vec3 p, float u0, float u1, float u2, gb_light_sample *ls)
{
    if (tr->num_emitters == 0)
        return 0;
    uint32_t e = pick_emitter(tr, u0);
    float pick = tr->emitter_cdf[e + 1] - tr->emitter_cdf[e];
    if (!(pick > 0.0f))
        return 0;
    const gb_scene *sc = tr->scene;
    ls->emitter = e;
    if (tr->emitters[e].kind == GB_EMITTER_ENVIRONMENT) {
        float pdf;
        if (!gb_environment_sample(tr->env, u1, u2, &ls->wi, &ls->Li, &pdf))
            return 0;
        ls->pdf = pick * pdf;
        if (!(ls->pdf > 0.0f) || !isfinite(ls->pdf) || !(gb_vec3_max_comp(ls->Li) > 0.0f))
            return 0;
        ls->dist = INFINITY;
        ls->delta = 0;
        ls->tri = 0;
        ls->b1 = ls->b2 = 0.0f;
        ls->point = gb_vec3_madd(p, ls->wi, 2.0f * tr->scene_radius);
        return 1;
    }
    if (tr->emitters[e].kind == GB_EMITTER_PUNCTUAL) {
        const gb_light *L = &sc->lights[tr->emitters[e].index];
        gb_vec3 I = gb_v3(L->intensity[0], L->intensity[1], L->intensity[2]);
        ls->delta = 1;
        ls->pdf = pick;
        ls->tri = 0;
        ls->b1 = ls->b2 = 0.0f;
        if (L->type == GB_LIGHT_DIRECTIONAL) {
            ls->wi = gb_vec3_neg(gb_v3(L->direction[0], L->direction[1], L->direction[2]));
            ls->dist = INFINITY;
            ls->Li = I;
            ls->point = gb_vec3_madd(p, ls->wi, 2.0f * tr->scene_radius);
            return 1;
        }
        gb_vec3 q = gb_v3(L->position[0], L->position[1], L->position[2]);
        gb_vec3 d = gb_vec3_sub(q, p);
        float d2 = gb_vec3_dot(d, d);
        if (!(d2 > 0.0f))
            return 0;
        float dist = sqrtf(d2);
        ls->wi = gb_vec3_scale(d, 1.0f / dist);
        ls->dist = dist;
        ls->point = q;
        float att = 1.0f / d2;
        if (L->type == GB_LIGHT_SPOT) {
            /* glTF's smooth spot falloff: linear in cos between outer and inner cone, squared. */
            float cd = -gb_vec3_dot(ls->wi, gb_v3(L->direction[0], L->direction[1], L->direction[2]));
            float range = L->inner_cone_cos - L->outer_cone_cos;
            float t = range > 1e-6f ? gb_clampf((cd - L->outer_cone_cos) / range, 0.0f, 1.0f)
                                    : (cd >= L->outer_cone_cos ? 1.0f : 0.0f);
            att *= t * t;
        }
        if (!(att > 0.0f))
            return 0;
        ls->Li = gb_vec3_scale(I, att);
        return 1;
    }
    uint32_t t = tr->emitters[e].index;
    const uint32_t *ix = &sc->indices[3 * t];
    gb_vec3 bary = gb_sample_triangle(u1, u2);
    float b1 = bary.y, b2 = bary.z;
    gb_vec3 p0 = gb_vec3_load(sc->positions, ix[0]);
    gb_vec3 p1 = gb_vec3_load(sc->positions, ix[1]);
    gb_vec3 p2 = gb_vec3_load(sc->positions, ix[2]);
    gb_vec3 q = gb_vec3_add(gb_vec3_add(gb_vec3_scale(p0, 1.0f - b1 - b2), gb_vec3_scale(p1, b1)),
                            gb_vec3_scale(p2, b2));
    gb_vec3 d = gb_vec3_sub(q, p);
    float d2 = gb_vec3_dot(d, d);
    if (!(d2 > 0.0f))
        return 0;
    float dist = sqrtf(d2);
    gb_vec3 wi = gb_vec3_scale(d, 1.0f / dist);
    gb_vec3 ng = gb_vec3_load(tr->tri_ng, t);
    gb_vec3 Le = gb_emission_at(tr, t, b1, b2, ng, gb_vec3_neg(wi));
    /* Rays pass through an emitter's holes (MASK) or find it with probability alpha (BLEND):
     * the light sample weighs its emission by the same coverage, so that both agree (MIS). */
    if (tr->num_alpha_tris && sc->materials[sc->tri_material[t]].alpha_mode != GB_ALPHA_OPAQUE)
        Le = gb_vec3_scale(Le, gb_surface_coverage(sc, t, b1, b2));
    float cos_l = fabsf(gb_vec3_dot(ng, wi));
    if (!(gb_vec3_max_comp(Le) > 0.0f) || !(cos_l > 0.0f))
        return 0;
    float pdf = pick * d2 / (tr->tri_area[t] * cos_l);
    if (!(pdf > 0.0f) || !isfinite(pdf))
        return 0;
    ls->wi = wi;
    ls->dist = dist;
    ls->Li = Le;
    ls->pdf = pdf;
    ls->delta = 0;
    ls->tri = t;
    ls->b1 = b1;
    ls->b2 = b2;
    ls->point = q;
    return 1;
}

int gb_light_visible(const gb_tracer *tr, gb_vec3 p, gb_vec3 n, const gb_light_sample *ls, uint64_t *rays)
{
    gb_vec3 o = gb_offset_ray_origin(tr, p, n);
    (*rays)++;
    if (isinf(ls->dist))
        return !gb_tracer_occluded(tr, o, ls->wi, INFINITY);
    gb_vec3 q = ls->point;
    if (!ls->delta) {
        gb_vec3 nl = gb_vec3_load(tr->tri_ng, ls->tri);
        q = gb_offset_ray_origin(tr, q, gb_vec3_dot(nl, gb_vec3_sub(o, q)) < 0.0f ? gb_vec3_neg(nl) : nl);
    }
    gb_vec3 d = gb_vec3_sub(q, o);
    float len = gb_vec3_length(d);
    if (!(len > 0.0f))
        return 1; /* both ends offset to one point: nothing lies between */
    return !gb_tracer_occluded(tr, o, gb_vec3_scale(d, 1.0f / len), len * (1.0f - 1e-4f));
}

float gb_light_pdf_area(const gb_tracer *tr, uint32_t tri, gb_vec3 p, gb_vec3 q)
{
    float pick = tr->tri_pick_pdf[tri];
    if (!(pick > 0.0f))
        return 0.0f;
    gb_vec3 d = gb_vec3_sub(q, p);
    float d2 = gb_vec3_dot(d, d);
    float cos_l = fabsf(gb_vec3_dot(gb_vec3_load(tr->tri_ng, tri), d)) / sqrtf(d2);
    if (!(cos_l > 0.0f))
        return 0.0f;
    return pick * d2 / (tr->tri_area[tri] * cos_l);
}

gb_vec3 gb_light_escaped(const gb_tracer *tr, gb_vec3 dir, float *pdf)
{
    *pdf = 0.0f;
    if (!tr->env)
        return gb_v3s(0.0f);
    if (tr->env_pick > 0.0f)
        *pdf = tr->env_pick * gb_environment_pdf(tr->env, dir);
    return gb_environment_eval(tr->env, dir);
}
