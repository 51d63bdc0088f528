/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_SHADING_H
#define GB_GBGI_SHADING_H

#include "common/bsdf.h"
#include "common/material.h"
#include "common/vec.h"

/* The BSDFs of the gbgi kernels (OpenCL C only): a voxel's representative BSDF, and f(wo, ·) for
 * one wo and many wi, Lambert alone under -DGB_LAMBERT_ONLY (gbgi/gbgi.cl). */

/* A voxel's representative BSDF (DESIGN §5): its material with the mean albedo of its records
 * (textures included) as base colour, and its clearcoat factors. */
GB_FN gb_bsdf material_bsdf(const __global gb_material *m, gb_vec3 albedo)
{
    gb_bsdf b = gb_bsdf_make(albedo, m->metallic, m->roughness,
                             gb_v3(m->specular_color[0], m->specular_color[1], m->specular_color[2]), m->specular,
                             m->transmission, m->ior, m->flags);
    gb_bsdf_add_coat(&b, m->clearcoat, m->clearcoat_roughness);
    return b;
}

/* f(wo, ·) of the scene's BSDF for one wo and many wi (gb_bsdf_wo_make, then eval_f per wi),
 * reduced to Lambert when the scene has nothing else. */
GB_FN gb_bsdf_wo eval_prep(const gb_bsdf *b, gb_vec3 wo)
{
#ifdef GB_LAMBERT_ONLY
    gb_bsdf_wo c = {0};
    c.wo_z = wo.z;
    return c;
#else
    return gb_bsdf_wo_make(b, wo);
#endif
}
GB_FN gb_vec3 eval_f(const gb_bsdf *b, const gb_bsdf_wo *c, gb_vec3 wi, int diffuse)
{
#ifdef GB_LAMBERT_ONLY
    (void)diffuse;
    if (!(c->wo_z * wi.z > 0.0f))
        return gb_v3s(0.0f);
    return gb_vec3_scale(b->base_color, GB_INV_PI);
#else
    return gb_bsdf_eval_wo_lobes(b, c, wi, diffuse);
#endif
}

#endif
