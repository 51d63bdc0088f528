/* SPDX-License-Identifier: MIT */
#ifndef GB_TRACE_TRACER_H
#define GB_TRACE_TRACER_H

#include <stdint.h>

#include "common/vec.h"
#include "core/status.h"
#include "scene/scene.h"

/* The ray-casting core shared by both integrators: an Embree 3 BVH over the flattened scene,
 * per-triangle geometric data, and the light-selection distribution for next-event estimation.
 * Read-only after creation, so any number of threads may trace at once. */

/* One light the NEE distribution can pick: an emissive triangle, a punctual light or the
 * environment (scene/environment.h). */
enum { GB_EMITTER_TRIANGLE = 0, GB_EMITTER_PUNCTUAL = 1, GB_EMITTER_ENVIRONMENT = 2 };

typedef struct gb_emitter {
    uint32_t kind;  /* GB_EMITTER_* */
    uint32_t index; /* triangle index or gb_scene.lights index (0 for the environment) */
} gb_emitter;

typedef struct gb_tracer {
    const gb_scene *scene;  /* not owned */
    void *rtc_device;       /* RTCDevice */
    void *rtc_scene;        /* RTCScene */
    float *tri_ng;          /* 3 per triangle: unit geometric normal of the CCW front face */
    float *tri_area;        /* per triangle */
    uint32_t num_emitters;
    gb_emitter *emitters;
    float *emitter_cdf;     /* num_emitters + 1 entries, cdf[0] = 0, cdf[n] = 1 */
    float *tri_pick_pdf;    /* per triangle: probability that NEE picks it (0 if not emissive) */
    const struct gb_environment *env; /* the scene's environment (not owned), or NULL */
    float env_pick;         /* probability that NEE picks the environment (0: none, or black) */
    float scene_radius;     /* bounding-sphere radius (directional lights cover its disc) */
    float offset_scale;     /* gb_offset_ray_origin's length scale: 1, or for a scene smaller
                             * than a metre the power of two at or above its radius */
    float scene_center[3];
    /* Triangles whose material is not OPAQUE (alphaMode MASK or BLEND) are Embree geometry 1,
     * with filter functions that let rays through their holes (gb_surface_coverage); the rest
     * are geometry 0, without any. geom_tri[g][primID] is the scene's triangle index, and
     * geom_tri[0] is NULL when geometry 1 is empty (the primID is then the triangle index). */
    uint32_t num_alpha_tris;
    uint32_t *geom_tri[2];
} gb_tracer;

/* Builds the BVH (Embree errors are logged and return GB_EMBREE) and the emitter distribution
 * (by power: luminance(Le)·area·π for triangles, ×2 when double-sided; 4π·I for point and spot
 * lights; π·R²·E for directional lights). The environment, when the scene has one, takes half
 * of the picks (all of them alone). By power (π·R²·∫luminance(L)dω, what it sends through the
 * scene's bounding sphere) it took 99.9% outdoors beside a lamp and 90% in the Cornell box open
 * to a grey sky, where most shading points see it only through the opening. 48×32, 16 spp,
 * relMSE over four seeds against 4096 spp, by power / ½ / ¼ / ¾: outdoors pt 2.35 / 0.050 /
 * 0.099 / 0.032, gbgi 0.28 / 0.0064 / 0.0105 / 0.0045; Cornell pt 0.047 / 0.019 / 0.017 /
 * 0.026, gbgi 0.0032 / 0.0022 / 0.0022 / 0.0025.
 * The scene (and its environment) must outlive the tracer. */
gb_status gb_tracer_create(const gb_scene *scene, gb_tracer **out);
void gb_tracer_destroy(gb_tracer *tracer);

/* A closest hit. t < 0 means a miss. */
typedef struct gb_ray_hit {
    float t;
    float b1, b2;  /* barycentrics of vertices 1 and 2 */
    uint32_t tri;
} gb_ray_hit;

/* Traces a ray from org along unit dir over (0, tmax). Every query (this, the occlusion test
 * and the packets) passes through MASK holes and through BLEND surfaces with probability
 * 1 − alpha, decided by a hash of the ray (its origin's and direction's bits) and the
 * triangle: the same ray always gets the same answer, whatever the thread or the query. */
gb_ray_hit gb_tracer_intersect(const gb_tracer *tr, gb_vec3 org, gb_vec3 dir, float tmax);

/* 1 when something blocks the open segment (0, tmax) from org along unit dir. */
int gb_tracer_occluded(const gb_tracer *tr, gb_vec3 org, gb_vec3 dir, float tmax);

/* Traces 16 coherent rays as one Embree packet; valid[i] = 0 skips lane i. */
void gb_tracer_intersect16(const gb_tracer *tr, const int *valid, const gb_vec3 *org,
                           const gb_vec3 *dir, gb_ray_hit *hits);

/* Offsets a surface point along the geometric normal n (pointing to the side the new ray
 * leaves from) so that the ray cannot re-hit its own triangle, with an offset that grows with
 * the coordinates' magnitude (Wächter & Binder, "A Fast and Robust Method for Avoiding
 * Self-Intersection", Ray Tracing Gems ch. 6). The chapter's fixed offset near the origin
 * (1/65536 within 1/32 of it) assumes scenes of about unit size; both scale with
 * tr->offset_scale, so that a scene modelled in kilometres as a millimetre renders alike. */
gb_vec3 gb_offset_ray_origin(const gb_tracer *tr, gb_vec3 p, gb_vec3 n);

#endif
