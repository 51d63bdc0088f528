/* SPDX-License-Identifier: MIT */
#ifndef GB_TRACE_SHADE_H
#define GB_TRACE_SHADE_H

#include "common/bsdf.h"
#include "trace/tracer.h"

/* A surface point with its textures resolved: everything an integrator needs to shade it. */
typedef struct gb_surface {
    gb_vec3 p;        /* position */
    gb_vec3 ng;       /* unit geometric normal of the CCW front face */
    gb_vec3 ns;       /* unit shading normal (interpolated, normal-mapped), on ng's side */
    gb_vec3 n_smooth; /* the interpolated normal before normal mapping: the clearcoat's over
                       * the emission (gb_surface_emission, gb_emission_at) */
    gb_frame frame;   /* shading frame around ns */
    float u, v;       /* TEXCOORD_0 */
    uint32_t tri;
    uint32_t material;
    gb_vec3 Le;       /* emitted radiance of the front face (0 if not emissive) */
    int double_sided; /* emission from both faces */
    gb_bsdf bsdf;
} gb_surface;

/* Fills *s for the hit h (interpolated from the triangle, so it needs no ray). */
void gb_surface_from_hit(const gb_tracer *tr, const gb_ray_hit *h, gb_surface *s);

/* Radiance emitted by s toward direction w (unit, pointing away from the surface): Le on the
 * front face, also on the back face when double-sided, else 0 (DESIGN §2); under a clearcoat
 * times 1 − clearcoat·F_c(w·n_smooth) (KHR_materials_clearcoat). */
gb_vec3 gb_surface_emission(const gb_surface *s, gb_vec3 w);

/* Radiance emitted by triangle tri at barycentrics (b1, b2) toward w (DESIGN §2 faces), without
 * shading the whole surface: what light sampling needs. ng is the triangle's unit normal. */
gb_vec3 gb_emission_at(const gb_tracer *tr, uint32_t tri, float b1, float b2, gb_vec3 ng, gb_vec3 w);

/* Samples a texture (bilinear or nearest, with its wrap modes) at (u, v): RGBA in out[4]. */
void gb_texture_sample(const gb_texture *t, float u, float v, float *out);

/* Samples texture tex (an index into sc->textures; out of range gives opaque white) as material
 * mat's reference slot GB_TEX_* sees it at a point whose TEXCOORD_0 is uv[0..1] and TEXCOORD_1
 * uv[2..3]: through that reference's UV set and KHR_texture_transform (sc->tex_maps). */
void gb_material_texture(const gb_scene *sc, uint32_t mat, int slot, int tex, const float *uv, float *out);

/* Coverage of triangle tri at barycentrics (b1, b2) for the rays that meet it (DESIGN §2,
 * alphaMode): alpha = baseColorFactor.a × baseColorTexture.a × COLOR_0.a; OPAQUE gives 1, MASK
 * 1 where alpha ≥ alphaCutoff and 0 elsewhere (a hole), BLEND alpha clamped to [0, 1] (the
 * probability that a ray stops there). */
float gb_surface_coverage(const gb_scene *sc, uint32_t tri, float b1, float b2);

#endif
