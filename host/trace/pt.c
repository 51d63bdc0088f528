/* SPDX-License-Identifier: MIT */
#include "trace/render.h"

#include <math.h>
#include <omp.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "common/rng.h"
#include "common/sampling.h"
#include "core/alloc.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/signal.h"
#include "dist/dist.h"
#include "trace/camera.h"
#include "trace/lights.h"
#include "trace/shade.h"

/* Random dimensions of one sample: the pixel jitter from the pixel's scrambled Sobol sequence
 * (gb_pixel_jitter), then per bounce 3 for the light sample, 3 for the BSDF sample and 1 for
 * Russian roulette from the counter-based generator. Every number is a function of (seed,
 * pixel, sample, dimension). */

static float power_heuristic(float a, float b)
{
    float a2 = a * a, b2 = b * b;
    return (a2 + b2) > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

/* Continues a camera path from its first hit h (t < 0: a miss). DESIGN §2 conventions. The
 * emission of the camera ray's own hit counts emit_scale times (1/er: gb_emission_rays). */
static gb_vec3 trace_path(const gb_tracer *tr, int max_depth, gb_vec3 org, gb_vec3 dir, gb_ray_hit h, gb_rng *rng,
                          float emit_scale, uint64_t *rays)
{
    gb_vec3 L = gb_v3s(0.0f), beta = gb_v3s(1.0f);
    float prev_pdf = 0.0f;
    int prev_delta = 1;
    gb_vec3 prev_p = org;
    for (int depth = 1;; depth++) {
        if (h.t < 0.0f) {
            /* Escaped: the environment (DESIGN §2), MIS-weighted against its light sampling
             * unless the last bounce was a delta or this is the camera ray. */
            float pl;
            gb_vec3 Le = gb_light_escaped(tr, dir, &pl);
            if (gb_vec3_max_comp(Le) > 0.0f) {
                float w = prev_delta ? 1.0f : power_heuristic(prev_pdf, pl);
                L = gb_vec3_add(L, gb_vec3_scale(gb_vec3_mul(beta, Le), depth == 1 ? w * emit_scale : w));
            }
            break;
        }
        gb_surface s;
        gb_surface_from_hit(tr, &h, &s);
        gb_vec3 wo_w = gb_vec3_neg(dir);
        gb_vec3 Le = gb_surface_emission(&s, wo_w);
        if (gb_vec3_max_comp(Le) > 0.0f) {
            float w = 1.0f;
            if (!prev_delta) {
                float pl = gb_light_pdf_area(tr, s.tri, prev_p, s.p);
                w = power_heuristic(prev_pdf, pl);
            }
            L = gb_vec3_add(L, gb_vec3_scale(gb_vec3_mul(beta, Le), depth == 1 ? w * emit_scale : w));
        }
        if (depth >= max_depth)
            break;
        gb_vec3 wo = gb_frame_to_local(s.frame, wo_w);
        float side_o = gb_vec3_dot(wo_w, s.ng);
        int delta_only = gb_bsdf_is_delta(&s.bsdf);

        /* Next-event estimation: one light sample, MIS against BSDF sampling for area lights. */
        float ul0 = gb_rng_float(rng), ul1 = gb_rng_float(rng), ul2 = gb_rng_float(rng);
        if (!delta_only) {
            gb_light_sample ls;
            if (gb_light_sample_draw(tr, s.p, ul0, ul1, ul2, &ls)) {
                gb_vec3 wi = gb_frame_to_local(s.frame, ls.wi);
                float side_i = gb_vec3_dot(ls.wi, s.ng);
                gb_vec3 f = gb_bsdf_eval(&s.bsdf, wo, wi);
                if (gb_vec3_max_comp(f) > 0.0f && side_i * side_o != 0.0f) {
                    if (gb_light_visible(tr, s.p, side_i > 0.0f ? s.ng : gb_vec3_neg(s.ng), &ls, rays)) {
                        float w = ls.delta ? 1.0f : power_heuristic(ls.pdf, gb_bsdf_pdf(&s.bsdf, wo, wi));
                        float c = fabsf(wi.z) * w / ls.pdf;
                        L = gb_vec3_add(L, gb_vec3_scale(gb_vec3_mul(gb_vec3_mul(beta, f), ls.Li), c));
                    }
                }
            }
        }

        float ub0 = gb_rng_float(rng), ub1 = gb_rng_float(rng), ub2 = gb_rng_float(rng);
        float urr = gb_rng_float(rng);
        gb_bsdf_sampled bs;
        if (!gb_bsdf_sample(&s.bsdf, wo, ub0, ub1, ub2, &bs))
            break;
        gb_vec3 wi_w = gb_frame_to_world(s.frame, bs.wi);
        float side_i = gb_vec3_dot(wi_w, s.ng);
        /* Never leak through the geometric surface: a reflection must leave on wo's side, a
         * transmission on the other (shading normals can disagree with the geometry). */
        int transmit = (bs.flags & GB_SAMPLE_TRANSMIT) != 0;
        if (side_i * side_o == 0.0f || ((side_i * side_o < 0.0f) != transmit))
            break;
        beta = gb_vec3_mul(beta, bs.weight);
        prev_pdf = bs.pdf;
        prev_delta = (bs.flags & GB_SAMPLE_DELTA) != 0;
        prev_p = s.p;
        if (!(gb_vec3_max_comp(beta) > 0.0f))
            break;
        if (depth + 1 >= 5) {
            float q = gb_fminf(1.0f, gb_vec3_max_comp(beta));
            if (urr >= q)
                break;
            beta = gb_vec3_scale(beta, 1.0f / q);
        }
        org = gb_offset_ray_origin(tr, s.p, side_i > 0.0f ? s.ng : gb_vec3_neg(s.ng));
        dir = wi_w;
        (*rays)++;
        h = gb_tracer_intersect(tr, org, dir, INFINITY);
    }
    return L;
}

gb_vec3 gb_pt_sample(const gb_tracer *tr, const gb_render_opts *opts, const void *view, int px, int py, uint32_t s,
                     uint64_t *rays)
{
    const gb_view *v = view;
    gb_rng rng = gb_rng_init(opts->seed, (uint32_t)(py * v->width + px), s);
    float jx, jy;
    gb_pixel_jitter(opts->seed, (uint32_t)(py * v->width + px), s, &jx, &jy);
    gb_vec3 dir = gb_view_ray_dir(v, (float)px + jx, (float)py + jy);
    (*rays)++;
    gb_ray_hit h = gb_tracer_intersect(tr, v->origin, dir, INFINITY);
    return trace_path(tr, opts->max_depth, v->origin, dir, h, &rng, 1.0f, rays);
}

uint64_t gb_emission_rays(const gb_tracer *tr, const void *view, uint64_t seed, int y, int x0, int n, uint32_t idx,
                          uint32_t er, double *row_sums, uint64_t *nonfinite)
{
    const gb_view *v = view;
    uint64_t eseed = gb_mix64(seed ^ 0x6a09e667f3bcc909ull);
    double inv = 1.0 / (double)er;
    for (uint32_t k = 1; k < er; k++) {
        gb_vec3 org[16], dir[16];
        gb_ray_hit hits[16];
        _Alignas(64) int valid[16];
        for (int i = 0; i < 16; i++) {
            valid[i] = i < n ? -1 : 0;
            org[i] = v->origin;
            dir[i] = v->forward;
            if (i < n) {
                float jx, jy;
                gb_pixel_jitter(eseed, (uint32_t)(y * v->width + x0 + i), idx * (er - 1u) + (k - 1u), &jx, &jy);
                dir[i] = gb_view_ray_dir(v, (float)(x0 + i) + jx, (float)y + jy);
            }
        }
        gb_tracer_intersect16(tr, valid, org, dir, hits);
        for (int i = 0; i < n; i++) {
            float pl;
            gb_vec3 Le = hits[i].t < 0.0f ? gb_light_escaped(tr, dir[i], &pl)
                                          : gb_emission_at(tr, hits[i].tri, hits[i].b1, hits[i].b2,
                                                           gb_vec3_load(tr->tri_ng, hits[i].tri), gb_vec3_neg(dir[i]));
            if (!(gb_vec3_max_comp(Le) > 0.0f))
                continue;
            if (!gb_vec3_is_finite(Le)) {
                (*nonfinite)++;
                continue;
            }
            double *p = &row_sums[3 * (size_t)(x0 + i)];
            p[0] += Le.x * inv;
            p[1] += Le.y * inv;
            p[2] += Le.z * inv;
        }
    }
    return (uint64_t)(er - 1u) * (uint64_t)n;
}

uint32_t gb_emit_rays_for(const gb_tracer *tr, const gb_render_opts *o, uint32_t default_rays)
{
    uint32_t er = o->emit_rays ? o->emit_rays : default_rays;
    if (er <= 1u)
        return 1u;
    if (tr->env_pick > 0.0f)
        return er; /* the environment seen behind the scene: its outline too */
    const gb_scene *sc = tr->scene;
    for (uint32_t m = 0; m < sc->num_materials; m++)
        if (sc->materials[m].emissive[0] > 0.0f || sc->materials[m].emissive[1] > 0.0f ||
            sc->materials[m].emissive[2] > 0.0f)
            return er;
    return 1u;
}

/* Renders samples [s0, s1) of every pixel of row y into sums (3 doubles per pixel of the row),
 * tracing camera rays as 16-wide Embree packets (coherent rays pay 3.6–4.4× there, see
 * DEPENDENCIES.md) and the rest of each path with single rays. */
static void render_row(const gb_tracer *tr, const gb_render_opts *o, const gb_view *v, int y, uint32_t s0,
                       uint32_t s1, double *sums, uint64_t *rays, uint64_t *nonfinite, int packets, uint32_t er)
{
    float emit_scale = er > 1u ? 1.0f / (float)er : 1.0f;
    for (uint32_t s = s0; s < s1; s++) {
        for (int x0 = 0; x0 < v->width; x0 += 16) {
            gb_rng rng[16];
            gb_vec3 org[16], dir[16];
            gb_ray_hit hits[16];
            _Alignas(64) int valid[16];
            int n = v->width - x0 < 16 ? v->width - x0 : 16;
            for (int i = 0; i < 16; i++) {
                valid[i] = i < n ? -1 : 0;
                org[i] = v->origin;
                dir[i] = v->forward;
                if (i < n) {
                    rng[i] = gb_rng_init(o->seed, (uint32_t)(y * v->width + x0 + i), s);
                    float jx, jy;
                    gb_pixel_jitter(o->seed, (uint32_t)(y * v->width + x0 + i), s, &jx, &jy);
                    dir[i] = gb_view_ray_dir(v, (float)(x0 + i) + jx, (float)y + jy);
                }
            }
            if (packets) {
                gb_tracer_intersect16(tr, valid, org, dir, hits);
            } else {
                for (int i = 0; i < n; i++)
                    hits[i] = gb_tracer_intersect(tr, org[i], dir[i], INFINITY);
            }
            *rays += (uint64_t)n;
            for (int i = 0; i < n; i++) {
                gb_vec3 L = trace_path(tr, o->max_depth, org[i], dir[i], hits[i], &rng[i], emit_scale, rays);
                if (!gb_vec3_is_finite(L)) {
                    (*nonfinite)++;
                    continue;
                }
                double *px = &sums[3 * (x0 + i)];
                px[0] += L.x;
                px[1] += L.y;
                px[2] += L.z;
            }
            if (er > 1u)
                *rays += gb_emission_rays(tr, v, o->seed, y, x0, n, s, er, sums, nonfinite);
        }
    }
}

/* Rank 0 gets the film rows of every other rank (issue 24): rank r renders rows r, r + N,
 * r + 2N, ... and sends them packed, in that order. */
static void gather_rows(gb_film *film, int rank, int ranks, double *buf)
{
    size_t row = 3 * (size_t)film->width;
    for (int r = 1; r < ranks; r++) {
        if (rank != 0 && rank != r)
            continue;
        size_t n = 0;
        for (int y = r; y < film->height; y += ranks)
            n++;
        if (rank == r) {
            for (int y = r, k = 0; y < film->height; y += ranks, k++)
                memcpy(buf + k * row, film->sum + (size_t)y * row, row * sizeof *buf);
            gb_dist_send_f64(0, 0, buf, n * row);
        } else {
            gb_dist_recv_f64(r, 0, buf, n * row);
            for (int y = r, k = 0; y < film->height; y += ranks, k++)
                memcpy(film->sum + (size_t)y * row, buf + k * row, row * sizeof *buf);
        }
    }
}

/* Under MPI (host/dist/dist.h) the ranks share each pass by rows: rank r renders rows r, r + N,
 * ... A pixel's sums depend on its own samples only, so every pixel gets the additions one
 * process makes, and the film is the same bytes; passes, whose sizes double, would leave ranks
 * idle. Rank 0 sizes the passes (--time follows its clock), the job agrees after each whether
 * it was interrupted anywhere (then every rank drops it), and rank 0's film gets the others'
 * rows at the end. */
gb_status gb_pt_render(const gb_tracer *tr, const gb_render_opts *o, gb_film *film, gb_render_stats *stats)
{
    const gb_scene *sc = tr->scene;
    if (o->camera < 0 || (uint32_t)o->camera >= sc->num_cameras)
        return gb_errorf(GB_USAGE, "%s: camera %d does not exist (the scene has %u)", sc->path, o->camera,
                         sc->num_cameras);
    gb_view view;
    gb_view_init(&view, &sc->cameras[o->camera], o->width, o->height);
    const int rank = gb_dist_rank(), ranks = gb_dist_size();
    const int my_rows = o->height > rank ? (o->height - rank + ranks - 1) / ranks : 0;
    size_t npx = (size_t)o->width * (size_t)o->height;
    double *pass = gb_calloc(npx * 3, sizeof(double));
    gb_status st = gb_dist_agree(pass ? GB_OK : gb_errorf(GB_NOMEM, "pt: out of memory for a %dx%d film", o->width,
                                                            o->height));
    if (st) {
        gb_free(pass);
        return st;
    }
    int packets = 1;
    {
        const char *e = getenv("GBGI_NO_PACKETS");
        if (e && *e == '1')
            packets = 0;
    }
    uint32_t er = gb_emit_rays_for(tr, o, 1u);
    int threads = o->threads > 0 ? o->threads : omp_get_max_threads();
    gb_progress prog;
    gb_progress_init(&prog, "pt", o->quiet || rank != 0);
    double t0 = gb_time_now();
    atomic_uint_fast64_t rays_total = 0, nonfinite_total = 0;
    atomic_int rows_done = 0;
    uint32_t done = 0;
    uint32_t target = o->spp;
    if (o->time_limit > 0.0 && target == 0)
        target = UINT32_MAX;
    /* Passes of doubling size (1, 1, 2, 4, ...): each finished pass is in the film, so an
     * interruption (SIGINT/SIGTERM) keeps everything but the pass it stops. The schedule
     * depends only on spp (or on the clock with --time), so images stay deterministic. */
    uint32_t step = 1;
    int stopped = 0;
    while (done < target) {
        uint32_t n = target - done;
        if (o->time_limit <= 0.0) {
            if (n > step)
                n = step;
            if (done > 0)
                step *= 2;
        } else if (rank == 0) {
            /* Size the pass from the measured speed so it ends near the deadline; at least 1. */
            double el = gb_time_now() - t0;
            if (el >= o->time_limit)
                n = 0;
            if (n && done > 0) {
                double per = el / done;
                double fit = (o->time_limit - el) / per;
                uint32_t want = fit < 1.0 ? 1u : (fit > 1e6 ? 1000000u : (uint32_t)fit);
                step = want < 2 * step ? want : 2 * step;
            }
            if (n > step)
                n = step;
        }
        if (o->time_limit > 0.0) {
            gb_dist_bcast(&n, sizeof n); /* the ranks stop together */
            if (n == 0)
                break;
        }
        uint32_t s0 = done, s1 = done + n;
        for (size_t i = 0; i < npx * 3; i++)
            pass[i] = 0.0;
        atomic_store(&rows_done, 0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
        for (int k = 0; k < my_rows; k++) {
            if (gb_interrupted())
                continue;
            int y = rank + k * ranks;
            uint64_t rays = 0, nonfinite = 0;
            render_row(tr, o, &view, y, s0, s1, &pass[(size_t)3 * y * o->width], &rays, &nonfinite, packets, er);
            atomic_fetch_add(&rays_total, rays);
            atomic_fetch_add(&nonfinite_total, nonfinite);
            int r = atomic_fetch_add(&rows_done, 1) + 1;
            double frac = (double)s0 + (double)n * r / my_rows;
            double total = o->time_limit > 0.0 ? (o->spp ? o->spp : 0) : (double)o->spp;
            if (o->time_limit > 0.0 && !(total > 0.0)) {
                double el = gb_time_now() - t0;
                total = el > 0.0 ? frac * o->time_limit / el : frac;
            }
            gb_progress_update(&prog, frac, total, atomic_load(&rays_total), 0, 0);
        }
        if (gb_dist_agree(gb_interrupted() ? GB_INTERRUPTED : GB_OK) == GB_INTERRUPTED) {
            stopped = 1; /* the unfinished pass is dropped: every pixel keeps the same spp */
            break;
        }
        gb_film_add_sums(film, pass, n);
        done = s1;
    }
    gb_progress_finish(&prog);
    if (ranks > 1)
        gather_rows(film, rank, ranks, pass);
    gb_free(pass);
    uint64_t counts[2] = {atomic_load(&rays_total), atomic_load(&nonfinite_total)};
    gb_dist_allreduce_u64(counts, 2, GB_DIST_SUM);
    stats->seconds = gb_time_now() - t0;
    stats->rays = counts[0];
    stats->nonfinite = counts[1];
    stats->spp = done;
    return stopped ? GB_INTERRUPTED : GB_OK;
}
