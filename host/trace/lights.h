/* SPDX-License-Identifier: MIT */
#ifndef GB_TRACE_LIGHTS_H
#define GB_TRACE_LIGHTS_H

#include "trace/tracer.h"

/* One next-event-estimation sample toward a light, before visibility. */
typedef struct gb_light_sample {
    gb_vec3 wi;       /* unit direction from the shading point toward the light */
    float dist;       /* distance to the light point (INFINITY for directional lights) */
    gb_vec3 Li;       /* incident radiance (area) or intensity/d² resp. irradiance (punctual) */
    float pdf;        /* solid-angle pdf (area), or the pick probability (punctual, delta) */
    int delta;        /* punctual light: no MIS, weight 1 */
    uint32_t emitter; /* index into tr->emitters */
    uint32_t tri;     /* emissive triangle, when an area light */
    float b1, b2;     /* barycentrics of the light point on tri */
    gb_vec3 point;    /* the light point (area and point/spot lights) */
} gb_light_sample;

/* Picks an emitter by power and a point on it (uniform by area), or a direction of the
 * environment (its importance sampling: dist = INFINITY, delta = 0), as seen from p. Returns 0
 * when there is nothing to sample (no emitter, back face, zero radiance, degenerate geometry).
 * The caller traces the shadow ray. u0 picks the emitter, u1/u2 the point or direction. */
int gb_light_sample_draw(const gb_tracer *tr, gb_vec3 p, float u0, float u1, float u2, gb_light_sample *ls);

/* Whether light sample ls, drawn from surface point p, is visible from it: the shadow ray
 * leaves p offset along n (its geometric normal on the side of ls.wi) and ends at the light
 * point offset off its own triangle toward p (as pbrt's SpawnRayTo), so that neither end's
 * surface can block it however small the scene or far the light. Counts one ray in *rays. */
int gb_light_visible(const gb_tracer *tr, gb_vec3 p, gb_vec3 n, const gb_light_sample *ls, uint64_t *rays);

/* Solid-angle pdf with which gb_light_sample_draw() would have chosen point q on emissive
 * triangle tri from p (the MIS weight of a BSDF-sampled hit on an emitter). */
float gb_light_pdf_area(const gb_tracer *tr, uint32_t tri, gb_vec3 p, gb_vec3 q);

/* Radiance seen by a ray that escapes the scene along unit dir (the environment's, else 0),
 * and in *pdf the solid-angle pdf with which gb_light_sample_draw() would have drawn dir (for
 * the MIS weight of a BSDF-sampled escape; 0 without an environment). */
gb_vec3 gb_light_escaped(const gb_tracer *tr, gb_vec3 dir, float *pdf);

#endif
