/* SPDX-License-Identifier: MIT */
#ifndef GB_TRACE_RENDER_H
#define GB_TRACE_RENDER_H

#include <stdint.h>

#include "core/status.h"
#include "image/film.h"
#include "trace/tracer.h"

/* Options shared by both integrators (the CLI fills them; DESIGN §2 for their meaning). */
typedef struct gb_render_opts {
    int width, height;
    uint32_t spp;       /* samples per pixel; with time_limit > 0 an upper bound (0 = unbounded) */
    double time_limit;  /* seconds of rendering, 0 = none */
    int max_depth;      /* path segments including the camera ray (Mitsuba's max_depth) */
    uint64_t seed;
    int threads;        /* 0 = all cores */
    int camera;         /* index into gb_scene.cameras */
    int quiet;
    uint32_t emit_rays; /* camera rays per camera sample for the emission it sees directly, emit_rays − 1
                         * of them looking for nothing else (0: the integrator's default,
                         * 1 for pt, GB_GBGI_EMIT_RAYS for gbgi) */
} gb_render_opts;

/* gbgi's default emit_rays: its camera samples cost several times pt's, so emitters' outlines
 * (coverage noise, the same per camera ray for both) took most of its error (README). */
#define GB_GBGI_EMIT_RAYS 4u
#define GB_EMIT_RAYS_MAX 256u

typedef struct gb_render_stats {
    uint64_t rays;       /* every ray cast: camera, continuation and shadow rays */
    uint64_t nonfinite;  /* samples dropped because they were NaN or Inf */
    uint32_t spp;        /* samples per pixel rendered */
    double seconds;      /* wall time of the render loop */
} gb_render_stats;

/* Unidirectional path tracing with NEE and MIS (power heuristic), Russian roulette from depth 5.
 * Adds its samples to film (which must be width × height). Deterministic: the same options give
 * the same film whatever the thread count, and under MPI (host/dist/dist.h, every rank calls
 * it) whatever the rank count: the ranks share each pass by rows, and rank 0's film gets them
 * all. */
gb_status gb_pt_render(const gb_tracer *tr, const gb_render_opts *opts, gb_film *film, gb_render_stats *stats);

/* The emission (or environment, for a miss) that er − 1 more camera rays of camera sample idx
 * see directly, for the pixels
 * x0 .. x0+n−1 (n ≤ 16) of row y: each ray adds Le/er to row_sums[3x .. 3x+2] (3 doubles per
 * pixel of the row; the camera sample itself adds its own Le/er). Their jitter is a second
 * Owen-scrambled Sobol sequence of the pixel (another seed), index idx·(er − 1) + k, so these
 * rays are stratified among themselves too. Non-finite emission is counted in *nonfinite and
 * dropped. view is a gb_view. Returns the rays traced. */
uint64_t gb_emission_rays(const gb_tracer *tr, const void *view, uint64_t seed, int y, int x0, int n, uint32_t idx,
                          uint32_t er, double *row_sums, uint64_t *nonfinite);

/* Camera rays per camera sample for a render of this scene: o->emit_rays (or the default
 * given), and 1 when no material of the scene emits and it has no environment (nothing to
 * see). */
uint32_t gb_emit_rays_for(const gb_tracer *tr, const gb_render_opts *o, uint32_t default_rays);

/* Radiance of one camera path for pixel (px, py), sample index s: the pt estimator, exposed for
 * tests. rays counts the rays it casts. */
gb_vec3 gb_pt_sample(const gb_tracer *tr, const gb_render_opts *opts, const void *view, int px, int py,
                     uint32_t s, uint64_t *rays);

#endif
