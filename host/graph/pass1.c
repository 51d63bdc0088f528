/* SPDX-License-Identifier: MIT */
/* gbgi pass 1 (DESIGN §3): camera paths traced with Embree on the host, one hit record per
 * non-specular vertex. */
#include <math.h>
#include <omp.h>
#include <stdatomic.h>
#include <string.h>

#include "common/pack.h"
#include "common/rng.h"
#include "common/sampling.h"
#include "core/alloc.h"
#include "core/log.h"
#include "gbgi/records.h"
#include "graph/gbgi.h"
#include "trace/camera.h"
#include "trace/lights.h"
#include "trace/shade.h"

void gb_records_free(gb_records *r)
{
    gb_free(r->pos);
    gb_free(r->n_oct);
    gb_free(r->wo_oct);
    gb_free(r->mat);
    gb_free(r->wl_oct);
    gb_free(r->albedo);
    gb_free(r->ll);
    gb_free(r->wb_oct);
    gb_free(r->inv_qb);
    gb_free(r->eb);
    gb_free(r->tb);
    memset(r, 0, sizeof *r);
}

void gb_samples_free(gb_samples *s)
{
    gb_free(s->first);
    gb_free(s->chain);
    gb_free(s->bsdf);
    memset(s, 0, sizeof *s);
}

static int grow(void **p, size_t elem, uint32_t cap)
{
    void *q = gb_realloc(*p, elem * cap);
    if (!q)
        return 0;
    *p = q;
    return 1;
}

static gb_status records_reserve(gb_records *r, uint32_t need)
{
    if (need <= r->capacity)
        return GB_OK;
    uint32_t cap = r->capacity ? r->capacity : 256;
    while (cap < need) {
        if (cap > UINT32_MAX / 2)
            return gb_errorf(GB_NOMEM, "gbgi: too many hit records (%u) in one round", need);
        cap *= 2;
    }
    if (!grow((void **)&r->pos, 3 * sizeof(float), cap) || !grow((void **)&r->n_oct, 4, cap) ||
        !grow((void **)&r->wo_oct, 4, cap) || !grow((void **)&r->mat, 4, cap) || !grow((void **)&r->wl_oct, 4, cap) || !grow((void **)&r->albedo, 4, cap) ||
        !grow((void **)&r->ll, 3 * sizeof(float), cap) || !grow((void **)&r->wb_oct, 4, cap) ||
        !grow((void **)&r->inv_qb, sizeof(float), cap) || !grow((void **)&r->eb, 3 * sizeof(float), cap) ||
        !grow((void **)&r->tb, 3 * sizeof(float), cap))
        return gb_errorf(GB_NOMEM, "gbgi: out of host memory for %u hit records", cap);
    r->capacity = cap;
    return GB_OK;
}

static void set3(float *a, uint32_t i, gb_vec3 v)
{
    a[3 * i] = v.x;
    a[3 * i + 1] = v.y;
    a[3 * i + 2] = v.z;
}

static void add3(float *a, uint32_t i, gb_vec3 v)
{
    a[3 * i] += v.x;
    a[3 * i + 1] += v.y;
    a[3 * i + 2] += v.z;
}

/* Adds light c that a path found where it belongs: to *emit when emit is given (the camera
 * ray's own hit), to *pix before the path's first record (prev = GB_ID_NONE), else to the last
 * record's Eb, flagged GB_REC_CHAIN_EMIT when the chain since that record refracted. */
static void add_found(gb_records *rec, uint32_t prev, int refracted, gb_vec3 c, gb_vec3 *pix, gb_vec3 *emit)
{
    if (emit) {
        *emit = gb_vec3_add(*emit, c);
    } else if (prev == GB_ID_NONE) {
        *pix = gb_vec3_add(*pix, c);
    } else {
        add3(rec->eb, prev, c);
        if (refracted)
            rec->mat[prev] |= GB_REC_CHAIN_EMIT;
    }
}

/* One camera path from its first hit h (t < 0: a miss) of the camera ray org + t·dir; rng has
 * drawn the pixel jitter. Appends the path's records to rec (row-local indices), returns its
 * first record (or GB_ID_NONE), chain throughput and first-vertex BSDF; adds the emission of
 * the camera ray's own hit to *emit and what else reaches the camera before the first record
 * (emission through specular chains, their light samples) to *pix. A query (camera-only
 * sample) stops at its first record, which it writes without light sample or continuation. */
static gb_status trace_path(const gb_tracer *tr, const gb_render_opts *o, const gb_gbgi_opts *g, gb_rng rng,
                            gb_vec3 org, gb_vec3 dir, gb_ray_hit h, int query, gb_records *rec,
                            uint32_t *first_out, gb_vec3 *chain_out, gb_bsdf *bsdf_out, gb_vec3 *pix,
                            gb_vec3 *emit, uint64_t *rays)
{
    gb_vec3 T = gb_v3s(1.0f);
    /* Whether the chain since the last record refracted (GB_REC_CHAIN_EMIT). */
    int refracted = 0;
    /* Throughput of the whole path so far, for the roulette at chain vertices. */
    gb_vec3 beta = gb_v3s(1.0f);
    uint32_t prev = GB_ID_NONE;
    /* The last scattering vertex before the current one decides the MIS weight of emission
     * found here: none (camera or a delta bounce: weight 1), a record (balance heuristic
     * against its NEE, DESIGN §3) or a glossy chain vertex (power heuristic against its NEE,
     * as in pt). */
    enum { LAST_DELTA, LAST_RECORD, LAST_GLOSSY } last = LAST_DELTA;
    float last_pdf = 0.0f;
    gb_vec3 last_p = org;
    *first_out = GB_ID_NONE;
    *chain_out = gb_v3s(0.0f);
    for (int depth = 1;; depth++) {
        if (h.t < 0.0f) {
            /* Escaped: the environment, found like emission at the end of the segment (the
             * continuation's "miss" carries it in Eb with its MIS weight, so the graph reuses
             * it as any emitter's). */
            float pl;
            gb_vec3 Le = gb_light_escaped(tr, dir, &pl);
            if (gb_vec3_max_comp(Le) > 0.0f) {
                float w = last == LAST_DELTA ? 1.0f
                                             : (last == LAST_RECORD ? gb_mis_balance(last_pdf, pl)
                                                                    : gb_mis_power(last_pdf, pl));
                add_found(rec, prev, refracted, gb_vec3_scale(gb_vec3_mul(T, Le), w), pix,
                          depth == 1 ? emit : NULL);
            }
            break;
        }
        gb_surface sf;
        gb_surface_from_hit(tr, &h, &sf);
        gb_vec3 wo_w = gb_vec3_neg(dir);
        gb_vec3 Le = gb_surface_emission(&sf, wo_w);
        if (gb_vec3_max_comp(Le) > 0.0f) {
            float w = 1.0f;
            if (last != LAST_DELTA) {
                float pl = gb_light_pdf_area(tr, sf.tri, last_p, sf.p);
                w = last == LAST_RECORD ? gb_mis_balance(last_pdf, pl) : gb_mis_power(last_pdf, pl);
            }
            /* At depth 1, T = 1 and w = 1: the camera ray's own hit. */
            add_found(rec, prev, refracted, gb_vec3_scale(gb_vec3_mul(T, Le), w), pix, depth == 1 ? emit : NULL);
        }
        if (depth >= o->max_depth || !gb_bsdf_scatters(&sf.bsdf))
            break;
        gb_vec3 wo = gb_frame_to_local(sf.frame, wo_w);
        float side_o = gb_vec3_dot(wo_w, sf.ng);
        float ul0 = gb_rng_float(&rng), ul1 = gb_rng_float(&rng), ul2 = gb_rng_float(&rng);
        float ub0 = gb_rng_float(&rng), ub1 = gb_rng_float(&rng), ub2 = gb_rng_float(&rng);
        float urr = gb_rng_float(&rng);
        gb_bsdf_sampled bs;

        if (gb_bsdf_is_near_specular(&sf.bsdf, g->near_specular, g->glossy_voxels)) {
            /* Chain vertex: plain path tracing, its throughput goes into the segment. A glossy
             * (non-delta) one also samples a light, as pt does: with MIS against its BSDF
             * sampling, added where the segment's emission goes (the pixel before the first
             * record, else the record's Eb), so highlights of near-specular surfaces are not
             * left to BSDF sampling alone. */
            if (!gb_bsdf_is_delta(&sf.bsdf)) {
                gb_light_sample ls;
                if (gb_light_sample_draw(tr, sf.p, ul0, ul1, ul2, &ls)) {
                    gb_vec3 wl = gb_frame_to_local(sf.frame, ls.wi);
                    float side_l = gb_vec3_dot(ls.wi, sf.ng);
                    gb_vec3 f = gb_bsdf_eval(&sf.bsdf, wo, wl);
                    if (gb_vec3_max_comp(f) > 0.0f && side_l * side_o > 0.0f) {
                        if (gb_light_visible(tr, sf.p, side_l > 0.0f ? sf.ng : gb_vec3_neg(sf.ng), &ls, rays)) {
                            float w = ls.delta ? 1.0f : gb_mis_power(ls.pdf, gb_bsdf_pdf(&sf.bsdf, wo, wl));
                            gb_vec3 c = gb_vec3_scale(gb_vec3_mul(gb_vec3_mul(T, f), ls.Li),
                                                      gb_fabsf(wl.z) * w / ls.pdf);
                            add_found(rec, prev, refracted, c, pix, NULL);
                        }
                    }
                }
            }
            if (!gb_bsdf_sample(&sf.bsdf, wo, ub0, ub1, ub2, &bs))
                break;
            gb_vec3 wi_w = gb_frame_to_world(sf.frame, bs.wi);
            float side_i = gb_vec3_dot(wi_w, sf.ng);
            int transmit = (bs.flags & GB_SAMPLE_TRANSMIT) != 0;
            if (side_i * side_o == 0.0f || ((side_i * side_o < 0.0f) != transmit))
                break;
            T = gb_vec3_mul(T, bs.weight);
            beta = gb_vec3_mul(beta, bs.weight);
            /* Only a solid refracts (focuses, as a lens: a caustic); a thin-walled pane passes
             * light straight through, as smooth as the light it passes. */
            refracted |= transmit && (sf.bsdf.flags & GB_MAT_VOLUME);
            last = (bs.flags & GB_SAMPLE_DELTA) ? LAST_DELTA : LAST_GLOSSY;
            last_pdf = bs.pdf;
            last_p = sf.p;
            if (depth + 1 >= 5) {
                float q = gb_clampf(gb_vec3_max_comp(beta), 0.05f, 1.0f);
                if (!(urr < q))
                    break;
                T = gb_vec3_scale(T, 1.0f / q);
                beta = gb_vec3_scale(beta, 1.0f / q);
            }
            org = gb_offset_ray_origin(tr, sf.p, side_i > 0.0f ? sf.ng : gb_vec3_neg(sf.ng));
            dir = wi_w;
            (*rays)++;
            h = gb_tracer_intersect(tr, org, dir, INFINITY);
            continue;
        }

        gb_status st = records_reserve(rec, rec->count + 1);
        if (st)
            return st;
        uint32_t r = rec->count++;
        if (prev == GB_ID_NONE) {
            *first_out = r;
            *chain_out = T;
            *bsdf_out = sf.bsdf;
        } else {
            rec->mat[prev] |= GB_REC_HAS_NEXT;
            set3(rec->tb, prev, T);
        }
        set3(rec->pos, r, sf.p);
        /* The stored normal faces ω_o (reflective BSDFs are two-sided; transmissive ones are
         * never records), so that a voxel's records all see the same hemisphere: the two sides
         * of a thin wall never share a voxel, and the linear gather is exact on planes. */
        gb_vec3 n_face = gb_vec3_dot(sf.ns, wo_w) >= 0.0f ? sf.ns : gb_vec3_neg(sf.ns);
        rec->n_oct[r] = gb_oct_encode_fast(n_face);
        rec->wo_oct[r] = gb_oct_encode_fast(wo_w);
        rec->mat[r] = (sf.material & GB_REC_MAT_MASK) | (prev == GB_ID_NONE ? GB_REC_PRIMARY : 0u);
        rec->wl_oct[r] = rec->n_oct[r];
        rec->albedo[r] = gb_albedo_pack(sf.bsdf.base_color);
        set3(rec->ll, r, gb_v3s(0.0f));
        rec->wb_oct[r] = rec->n_oct[r];
        rec->inv_qb[r] = 0.0f;
        set3(rec->eb, r, gb_v3s(0.0f));
        set3(rec->tb, r, gb_v3s(0.0f));
        if (query)
            break;

        /* NEE: the visibility and radiance of one light sample, stored for every vertex that
         * shares this voxel. Its MIS weight is the balance heuristic against this vertex's
         * defensive continuation pdf (DESIGN §3). */
        gb_light_sample ls;
        if (gb_light_sample_draw(tr, sf.p, ul0, ul1, ul2, &ls)) {
            float side_l = gb_vec3_dot(ls.wi, sf.ng);
            rec->wl_oct[r] = gb_oct_encode_fast(ls.wi);
            if (side_l * side_o > 0.0f) {
                if (gb_light_visible(tr, sf.p, side_l > 0.0f ? sf.ng : gb_vec3_neg(sf.ng), &ls, rays)) {
                    gb_vec3 wl = gb_frame_to_local(sf.frame, ls.wi);
                    float w = ls.delta ? 1.0f : gb_mis_balance(ls.pdf, gb_bsdf_pdf_defensive(&sf.bsdf, wo, wl));
                    set3(rec->ll, r, gb_vec3_scale(ls.Li, w / ls.pdf));
                    if (!ls.delta && ls.pdf < GB_GBGI_WIDE_PDF)
                        rec->mat[r] |= GB_REC_WIDE_LIGHT;
                }
            }
        }

        /* Continuation: defensive sampling, so the sample may be reused for any ω_o. */
        if (!gb_bsdf_sample_defensive(&sf.bsdf, wo, ub0, ub1, ub2, &bs) || (bs.flags & GB_SAMPLE_DELTA) ||
            !(bs.pdf > 0.0f))
            break;
        gb_vec3 wi_w = gb_frame_to_world(sf.frame, bs.wi);
        rec->wb_oct[r] = gb_oct_encode_fast(wi_w);
        rec->inv_qb[r] = 1.0f / bs.pdf;
        float side_i = gb_vec3_dot(wi_w, sf.ng);
        if (side_i * side_o <= 0.0f)
            break; /* below the geometric surface: a zero-valued sample, nothing to trace */
        gb_vec3 Tn = gb_v3s(1.0f);
        if (depth + 1 >= (int)g->rr_depth) {
            /* Roulette on this bounce's own weight f·cos/q (the albedo, for Lambert), floored so
             * that the continuation stays a valid sample for the other vertices of the voxel
             * whose f differs (a survival probability of 0 would bias their reuse). Then every
             * surviving edge sample weighs f·cos/q·T ≈ 1, which keeps the transfer rows' noise
             * (and their energy clamp) small; a roulette on the path's throughput makes T up
             * to 20 and, in sparse voxels, rows above 1 (measured: 2.4% darker at one record
             * per voxel). */
            float q = gb_clampf(gb_vec3_max_comp(bs.weight), 0.05f, 1.0f);
            if (!(urr < q))
                break;
            Tn = gb_v3s(1.0f / q);
        }
        beta = gb_v3s(1.0f); /* a new segment starts: chain roulette follows its own throughput */
        T = Tn;
        refracted = 0;
        prev = r;
        last = LAST_RECORD;
        last_pdf = bs.pdf;
        last_p = sf.p;
        org = gb_offset_ray_origin(tr, sf.p, side_i > 0.0f ? sf.ng : gb_vec3_neg(sf.ng));
        dir = wi_w;
        (*rays)++;
        h = gb_tracer_intersect(tr, org, dir, INFINITY);
    }
    return GB_OK;
}

static gb_status append_records(gb_records *dst, const gb_records *src)
{
    if (src->count == 0)
        return GB_OK; /* nothing to copy (a row without records may have no arrays at all) */
    gb_status st = records_reserve(dst, dst->count + src->count);
    if (st)
        return st;
    uint32_t b = dst->count, n = src->count;
    memcpy(dst->pos + 3 * (size_t)b, src->pos, 3 * sizeof(float) * n);
    memcpy(dst->n_oct + b, src->n_oct, 4 * (size_t)n);
    memcpy(dst->wo_oct + b, src->wo_oct, 4 * (size_t)n);
    memcpy(dst->mat + b, src->mat, 4 * (size_t)n);
    memcpy(dst->wl_oct + b, src->wl_oct, 4 * (size_t)n);
    memcpy(dst->albedo + b, src->albedo, 4 * (size_t)n);
    memcpy(dst->ll + 3 * (size_t)b, src->ll, 3 * sizeof(float) * n);
    memcpy(dst->wb_oct + b, src->wb_oct, 4 * (size_t)n);
    memcpy(dst->inv_qb + b, src->inv_qb, sizeof(float) * n);
    memcpy(dst->eb + 3 * (size_t)b, src->eb, 3 * sizeof(float) * n);
    memcpy(dst->tb + 3 * (size_t)b, src->tb, 3 * sizeof(float) * n);
    dst->count += n;
    return GB_OK;
}

gb_status gb_gbgi_pass1(const gb_tracer *tr, const gb_render_opts *o, const gb_gbgi_opts *g, uint64_t seed,
                        uint32_t s_base, uint32_t spp, gb_records *rows, gb_records *rec, gb_records *qrec, gb_samples *smp,
                        double *sums, uint64_t *rays, uint64_t *nonfinite)
{
    const gb_scene *sc = tr->scene;
    gb_view view;
    gb_view_init(&view, &sc->cameras[o->camera], o->width, o->height);
    int H = o->height, W = o->width;
    uint32_t aa = g->aa ? g->aa : 1u;
    /* Camera rays per camera sample for the directly seen emission (gb_emission_rays). */
    uint32_t er = gb_emit_rays_for(tr, o, GB_GBGI_EMIT_RAYS);
    if ((uint64_t)W * (uint64_t)H * spp * aa >= GB_SAMPLE_QUERY)
        return gb_errorf(GB_NOMEM, "gbgi: too many pixel samples (%llu) in one round",
                         (unsigned long long)W * (unsigned long long)H * spp * aa);
    uint32_t ns = (uint32_t)W * (uint32_t)H * spp * aa;
    /* Camera-only samples draw from streams of their own (another seed). */
    uint64_t qseed = gb_mix64(seed ^ 0x71a5e0c3b2d4f681ull);
    gb_records *qrows = rows + H;
    gb_status st = GB_OK;
    if (ns > smp->capacity) {
        /* Grown, never shrunk: rounds reuse the arrays (and their pages) of the previous one. */
        if (!grow((void **)&smp->first, sizeof(uint32_t), ns) || !grow((void **)&smp->chain, 3 * sizeof(float), ns) ||
            !grow((void **)&smp->bsdf, sizeof(gb_bsdf), ns))
            return gb_errorf(GB_NOMEM, "gbgi: out of host memory for %u pixel samples", ns);
        smp->capacity = ns;
    }
    smp->count = ns;
    /* Reserve each row for ~4 records per path up front: one allocation per row and round
     * instead of a doubling series (whose copies and page faults cost ~10% of pass 1). */
    for (int y = 0; y < H; y++) {
        rows[y].count = 0;
        qrows[y].count = 0;
        uint64_t want = 4ull * (uint64_t)W * spp, qwant = (uint64_t)W * spp * (aa - 1u);
        if ((st = records_reserve(&rows[y], want < (1u << 24) ? (uint32_t)want : (1u << 24))) ||
            (aa > 1u && (st = records_reserve(&qrows[y], qwant < (1u << 24) ? (uint32_t)qwant : (1u << 24)))))
            return st;
    }
    atomic_int failed = 0;
    atomic_uint_fast64_t ray_total = 0, nonfinite_total = 0;
    int threads = o->threads > 0 ? o->threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int y = 0; y < H; y++) {
        if (atomic_load(&failed))
            continue;
        uint64_t r = 0, nonfinite_row = 0;
        /* The row's records through a local copy of its header: rows[] is one array, and the
         * threads' neighbouring headers share cache lines (writing count in place made every
         * record a cache-line transfer between the cores: ~20% of pass 1). */
        gb_records row = rows[y], qrow = qrows[y];
        /* Camera rays as 16-wide Embree packets (coherent: 3.6–4.4× faster than single rays,
         * DEPENDENCIES.md), each sample index s over the row in turn; the rest of every path is
         * traced with single rays. The order is fixed, so the records are too. */
        gb_status e = GB_OK;
        for (uint32_t s = 0; s < spp && !e; s++) {
            for (int x0 = 0; x0 < W && !e; x0 += 16) {
                /* k = 0: the path sample; k ≥ 1: camera-only samples of the same path slot. */
                for (uint32_t k = 0; k < aa && !e; k++) {
                    gb_rng rng[16];
                    gb_vec3 org[16], dir[16];
                    gb_ray_hit hits[16];
                    _Alignas(64) int valid[16];
                    int n = W - x0 < 16 ? W - x0 : 16;
                    for (int i = 0; i < 16; i++) {
                        valid[i] = i < n ? -1 : 0;
                        org[i] = view.origin;
                        dir[i] = view.forward;
                        if (i < n) {
                            rng[i] = k == 0 ? gb_rng_init(seed, (uint32_t)(y * W + x0 + i), s)
                                            : gb_rng_init(qseed, (uint32_t)(y * W + x0 + i), s * aa + k);
                            /* The render's sample index: the pixel's jitter sequence runs on
                             * across rounds, so all its samples so far stay stratified. */
                            float jx, jy;
                            gb_pixel_jitter(o->seed, (uint32_t)(y * W + x0 + i), (s_base + s) * aa + k, &jx, &jy);
                            dir[i] = gb_view_ray_dir(&view, (float)(x0 + i) + jx, (float)y + jy);
                        }
                    }
                    gb_tracer_intersect16(tr, valid, org, dir, hits);
                    r += (uint64_t)n;
                    for (int i = 0; i < n && !e; i++) {
                        int x = x0 + i;
                        uint32_t j = (((uint32_t)y * W + x) * spp + s) * aa + k;
                        gb_vec3 chain, pix = gb_v3s(0.0f), emit = gb_v3s(0.0f);
                        e = trace_path(tr, o, g, rng[i], org[i], dir[i], hits[i], k > 0, k > 0 ? &qrow : &row,
                                       &smp->first[j], &chain, &smp->bsdf[j], &pix, &emit, &r);
                        set3(smp->chain, j, chain);
                        pix = gb_vec3_add(pix, er > 1u ? gb_vec3_scale(emit, 1.0f / (float)er) : emit);
                        if (gb_vec3_is_finite(pix)) {
                            double *p = &sums[3 * ((size_t)y * W + x)];
                            p[0] += pix.x;
                            p[1] += pix.y;
                            p[2] += pix.z;
                        } else {
                            nonfinite_row++;
                        }
                    }
                    if (er > 1u && !e)
                        r += gb_emission_rays(tr, &view, o->seed, y, x0, n, (s_base + s) * aa + k, er,
                                              &sums[3 * (size_t)y * W], &nonfinite_row);
                }
            }
        }
        rows[y] = row;
        qrows[y] = qrow;
        if (e)
            atomic_store(&failed, (int)e);
        atomic_fetch_add(&ray_total, r);
        atomic_fetch_add(&nonfinite_total, nonfinite_row);
    }
    *rays += atomic_load(&ray_total);
    *nonfinite += atomic_load(&nonfinite_total);
    if (atomic_load(&failed)) {
        st = (gb_status)atomic_load(&failed);
        goto done;
    }
    /* Records are numbered over the rows in order, so that the numbering does not depend on the
     * thread schedule; rec (the host reference's input) gets them concatenated. Camera-only
     * records the same, among themselves, marked GB_SAMPLE_QUERY. */
    uint64_t base = 0, qbase = 0;
    uint32_t per_px = spp * aa;
    for (int y = 0; y < H; y++) {
        for (int x = 0; x < W; x++)
            for (uint32_t t = 0; t < per_px; t++) {
                uint32_t j = ((uint32_t)y * W + x) * per_px + t;
                if (smp->first[j] == GB_ID_NONE)
                    continue;
                smp->first[j] += t % aa ? (uint32_t)qbase | GB_SAMPLE_QUERY : (uint32_t)base;
            }
        base += rows[y].count;
        qbase += qrows[y].count;
        if (base >= GB_SAMPLE_QUERY || qbase >= GB_SAMPLE_QUERY - 1u) {
            st = gb_errorf(GB_NOMEM, "gbgi: too many hit records (%llu) in one round", (unsigned long long)(base + qbase));
            goto done;
        }
    }
    if (rec) {
        rec->count = 0;
        for (int y = 0; y < H; y++)
            if ((st = append_records(rec, &rows[y])))
                goto done;
    }
    if (qrec) {
        qrec->count = 0;
        for (int y = 0; y < H && aa > 1u; y++)
            if ((st = append_records(qrec, &qrows[y])))
                goto done;
    }
done:
    return st;
}
