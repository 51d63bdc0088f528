/* SPDX-License-Identifier: MIT */
/* The gather on the device (DESIGN §6): light-sample coverage, the irradiance vectors and their
 * average over the neighbourhood and the ring, and the primary gather of every pixel sample.
 * Part of the gbgi program (gbgi/gbgi.cl), and builds on its own
 * (tests/test_kernels_build.c). */
#pragma OPENCL FP_CONTRACT OFF
#include "common/bsdf.h"
#include "common/hash.h"
#include "common/material.h"
#include "common/pack.h"
#include "common/rng.h"
#include "common/sampling.h"
#include "common/vec.h"
#include "gbgi/cover.h"
#include "gbgi/fields.h"
#include "gbgi/irradiance.h"
#include "gbgi/keys.h"
#include "gbgi/lobes.h"
#include "gbgi/neighbours.h"
#include "gbgi/params.h"
#include "gbgi/records.h"
#include "gbgi/refine.h"
#include "gbgi/shading.h"

/* Light-sample coverage (gb_cover_light), once per voxel on its records in CSR order: p_ll scaled
 * in place after the transfer (whose weights evaluate each record in its own frame and read the
 * unscaled values) and before the irradiance vectors and the gather. Reads: vox_off, vox_recs and
 * n_oct (the subset's normals), p_n (each record's, in CSR order), p_wl. */
__kernel void gb_gbgi_cover(const __global uint *vox_off, const __global uint *vox_recs, const __global uint *n_oct,
                            const __global uint *p_n, const __global uint *p_wl, __global float *p_ll,
                            gb_gbgi_params p)
{
    uint v = get_global_id(0);
    if (v >= p.num_voxels)
        return;
    uint a = vox_off[v], n = vox_off[v + 1] - a;
    gb_vec3 ns[GB_COVER_S];
    uint codes[GB_COVER_S];
    uint s = gb_cover_subset(vox_recs, n_oct, a, n, ns, codes);
    int flat = gb_cover_flat(codes, s);
    for (uint q = a; q < a + n; q++) {
        if ((p_ll[3 * q] == 0.0f && p_ll[3 * q + 1] == 0.0f && p_ll[3 * q + 2] == 0.0f) ||
            (flat && p_n[q] == codes[0]))
            continue;
        float f = gb_cover_light(ns, codes, s, p_n[q], gb_oct_decode(p_wl[q]));
        p_ll[3 * q] *= f;
        p_ll[3 * q + 1] *= f;
        p_ll[3 * q + 2] *= f;
    }
}

/* Irradiance vectors (gbgi/irradiance.h), once per voxel after the transfer: the direct ones (the
 * light samples, scaled by gb_gbgi_cover) g[3v + c] = G_c, and the sums that gb_gbgi_smooth makes
 * the indirect (T, c) of: gi[3v + c] the continuations times the transfer's L, plus the
 * emission they found directly or through reflections only, in world directions, with
 * gi[3v].w the voxel's record count, gi[3v + 1].w its split flag and gi[3v + 2].w the number of
 * its lit records (gb_gbgi_record_lit: bit 3 of oct, gb_gbgi_keys); gc[v] the same at each
 * record's own cosine; ge[3v + c] the emission found through refraction (GB_OCT_CHAIN) where
 * at least GB_GBGI_CHAIN_MIN records found some (else it joins gi and gc), in world
 * directions (xyz) and at the own cosine (w). A mostly
 * diffuse voxel (gb_bsdf_mostly_diffuse of its representative BSDF) weights each sample by
 * the diffuse coupling g(n_v·ω) (g(cos) at the record's own normal for the own-cosine sums) and
 * marks g[3v].w = 1: its pixels gather the diffuse lobe from it and the glossy lobe sample by
 * sample. Reads: the permuted records of the voxel (p_n their normals), l, the voxel's normal,
 * albedo, key and material, and each record's oct through vox_recs. Writes: g, gi, gc, ge. */
__kernel void gb_gbgi_irradiance(const __global uint *vox_off, const __global uint *p_wl, const __global float *p_ll,
                                 const __global uint *p_wb, const __global float *p_iqb,
                                 const __global half *p_ebtb, const __global uint *p_node,
                                 const __global float4 *l, const __global float *vox_n,
                                 const __global float *vox_alb, const __global ulong *vkeys,
                                 const __global gb_material *materials, const __global uint *vox_recs,
                                 const __global uchar *oct, const __global uint *p_n, __global float4 *g,
                                 __global float4 *gi, __global float4 *gc, __global float4 *ge, gb_gbgi_params p)
{
    uint v = get_global_id(0);
    if (v >= p.num_voxels)
        return;
    uint a = vox_off[v], z = vox_off[v + 1];
#ifndef GB_LAMBERT_ONLY
    gb_vec3 nv = ld3(vox_n, v);
    uint m = gb_voxel_key_material(vkeys[v]);
    gb_bsdf fb = material_bsdf(&materials[m < p.num_materials ? m : 0u], ld3(vox_alb, v));
    int split = !(p.flags & GB_GBGI_EXACT_GATHER) && gb_bsdf_mostly_diffuse(&fb);
    const gb_bsdf *fbp = &fb;
#else
    const int split = 0;
    const gb_bsdf *fbp = 0; /* not read: nothing splits */
    const gb_vec3 nv = gb_v3s(0.0f);
#endif
    gb_vec3 gr = gb_v3s(0.0f), gg = gb_v3s(0.0f), gbl = gb_v3s(0.0f);
    gb_vec3 ir = gb_v3s(0.0f), ig = gb_v3s(0.0f), ib = gb_v3s(0.0f), own = gb_v3s(0.0f);
    gb_vec3 er = gb_v3s(0.0f), eg = gb_v3s(0.0f), eb = gb_v3s(0.0f), eown = gb_v3s(0.0f);
    uint lit = 0, chains = 0;
    float q2 = 0.0f; /* Σ luminance² of the records' own irradiance (gb_gbgi_ring_weight) */
    for (uint q = a; q < z; q++) {
        gb_vec3 wl = gb_oct_decode(p_wl[q]), wb = gb_oct_decode(p_wb[q]);
        gb_vec3 ll = ld3(p_ll, q);
        uint o = oct[vox_recs[q]];
        lit += (o & GB_OCT_LIT) != 0u; /* gb_gbgi_record_lit, from gb_gbgi_keys */
        chains += (o & GB_OCT_CHAIN) != 0u;
        gb_vec3 em = gb_vec3_scale(ld_eb(p_ebtb, q, p.eb_scale), p_iqb[q]), ind = gb_v3s(0.0f);
        uint node = p_node[q];
        if (node != GB_ID_NONE)
            ind = gb_vec3_scale(gb_vec3_mul(ld_tb(p_ebtb, q, p.tb_scale), ld4(l, node)), p_iqb[q]);
        /* Emission the continuation found directly (light that BSDF sampling found,
         * MIS-weighted against the light samples) or through a chain of reflections only (a
         * lamp seen in a mirror) is as smooth as the bounce light and is averaged over the
         * neighbourhood with it; light found through a chain that refracted (a caustic under
         * glass) stays the voxel's own (ge), where GB_GBGI_CHAIN_MIN records found some
         * (below). */
        if (!(o & GB_OCT_CHAIN)) {
            ind = gb_vec3_add(ind, em);
            em = gb_v3s(0.0f);
        }
        /* World-direction weight ww and own-frame weight wo (the record's own cosine). */
        gb_vec3 nr = gb_oct_decode(p_n[q]);
        float ww, wo = gb_gbgi_bounce_weights(fbp, split, nr, nv, wb, &ww);
        gb_vec3 rown = gb_vec3_scale(ind, wo); /* this record's own irradiance (for q2) */
        if (o & GB_OCT_WIDE) {
            /* A wide light's sample: bounce light (GB_GBGI_WIDE_PDF) from its direction wl. */
            float wwl, wol = gb_gbgi_bounce_weights(fbp, split, nr, nv, wl, &wwl);
            own = gb_vec3_add(own, gb_vec3_scale(ll, wol));
            rown = gb_vec3_add(gb_vec3_scale(ll, wol), rown);
            ir = gb_vec3_add(ir, gb_vec3_scale(wl, ll.x * wwl));
            ig = gb_vec3_add(ig, gb_vec3_scale(wl, ll.y * wwl));
            ib = gb_vec3_add(ib, gb_vec3_scale(wl, ll.z * wwl));
            ll = gb_v3s(0.0f);
        }
#ifndef GB_LAMBERT_ONLY
        if (split)
            ll = gb_vec3_scale(ll, gb_irradiance_weight(&fb, gb_vec3_dot(nv, wl)));
#endif
        own = gb_vec3_add(own, gb_vec3_scale(ind, wo));
        float y = gb_vec3_luminance(rown);
        q2 += y * y;
        eown = gb_vec3_add(eown, gb_vec3_scale(em, wo));
        ind = gb_vec3_scale(ind, ww);
        em = gb_vec3_scale(em, ww);
        er = gb_vec3_add(er, gb_vec3_scale(wb, em.x));
        eg = gb_vec3_add(eg, gb_vec3_scale(wb, em.y));
        eb = gb_vec3_add(eb, gb_vec3_scale(wb, em.z));
        gr = gb_vec3_add(gr, gb_vec3_scale(wl, ll.x));
        gg = gb_vec3_add(gg, gb_vec3_scale(wl, ll.y));
        gbl = gb_vec3_add(gbl, gb_vec3_scale(wl, ll.z));
        ir = gb_vec3_add(ir, gb_vec3_scale(wb, ind.x));
        ig = gb_vec3_add(ig, gb_vec3_scale(wb, ind.y));
        ib = gb_vec3_add(ib, gb_vec3_scale(wb, ind.z));
    }
    /* Light found through refraction by fewer than GB_GBGI_CHAIN_MIN records: averaged with
     * the bounce light after all. */
    if (chains < GB_GBGI_CHAIN_MIN) {
        ir = gb_vec3_add(ir, er);
        ig = gb_vec3_add(ig, eg);
        ib = gb_vec3_add(ib, eb);
        own = gb_vec3_add(own, eown);
        er = eg = eb = eown = gb_v3s(0.0f);
    }
    float inv_n = 1.0f / (float)(z - a);
    g[3 * v] = to4(gb_vec3_scale(gr, inv_n), split ? 1.0f : 0.0f);
    g[3 * v + 1] = (float4)(gg.x, gg.y, gg.z, 0.0f) * inv_n;
    g[3 * v + 2] = (float4)(gbl.x, gbl.y, gbl.z, 0.0f) * inv_n;
    gi[3 * v] = to4(ir, (float)(z - a));
    gi[3 * v + 1] = to4(ig, split ? 1.0f : 0.0f);
    gi[3 * v + 2] = to4(ib, (float)lit);
    gc[v] = to4(own, q2);
    ge[3 * v] = to4(er, eown.x);
    ge[3 * v + 1] = to4(eg, eown.y);
    ge[3 * v + 2] = to4(eb, eown.z);
}

/* One channel's indirect vector (T, c) (gb_tangential) from the sums s (world directions, xyz)
 * and c (own cosines) over cnt records (inv = 1/cnt). */
GB_FN float4 indirect_vector(float4 s, float c, gb_vec3 nv, float inv)
{
    gb_vec3 t = gb_tangential(gb_vec3_scale(gb_v3(s.x, s.y, s.z), inv), nv);
    return (float4)(t.x, t.y, t.z, c * inv);
}

/* gb_indirect_at on the three channels' (T, c) as float4 (T in xyz, c in w). */
GB_FN gb_vec3 indirect_at(gb_vec3 n, const float4 *e)
{
    return gb_indirect_at(n, gb_v3(e[0].x, e[0].y, e[0].z), gb_v3(e[1].x, e[1].y, e[1].z),
                          gb_v3(e[2].x, e[2].y, e[2].z), gb_v3(e[0].w, e[1].w, e[2].w));
}

/* Voxel u's vector x (its .w kept) turned from u's normal frame into v's (gb_vec3_rotate_between). */
GB_FN float4 rotated(float4 x, const __global float *vox_n, uint u, uint v)
{
    if (u == v)
        return x;
    gb_vec3 r = gb_vec3_rotate_between(gb_v3(x.x, x.y, x.z), ld3(vox_n, u), ld3(vox_n, v));
    return (float4)(r.x, r.y, r.z, x.w);
}

/* Adds the sums of neighbour (dx, dy, dz) of voxel v (key k; gb_gbgi_neighbour_key), turned into
 * v's normal frame, to s0, s1, s2 (gi) and sc (gc) where it exists, shares v's split flag and
 * sees the light as v does (gb_gbgi_lit_agree). */
GB_FN_INLINE void add_neighbour(const __global float4 *gi, const __global float4 *gc, const __global ulong *vtable,
                                const __global uint *vslot_ids, uint vmask, const __global float *vox_n, ulong k,
                                uint v, int dx, int dy, int dz, float4 *s0, float4 *s1, float4 *s2, float4 *sc)
{
    ulong nk = gb_gbgi_neighbour_key(k, dx, dy, dz);
    uint slot = nk == GB_KEY_EMPTY ? GB_ID_NONE : gb_hash_find_key(vtable, vmask, nk);
    uint u = slot == GB_ID_NONE ? GB_ID_NONE : vslot_ids[slot];
    if (u == GB_ID_NONE || gi[3 * u + 1].w != gi[3 * v + 1].w ||
        !gb_gbgi_lit_agree(gi[3 * v].w, gi[3 * v + 2].w, gi[3 * u].w, gi[3 * u + 2].w))
        return;
    *s0 += rotated(gi[3 * u], vox_n, u, v);
    *s1 += rotated(gi[3 * u + 1], vox_n, u, v);
    *s2 += rotated(gi[3 * u + 2], vox_n, u, v);
    *sc += gc[u];
}

/* The indirect irradiance vectors, once per voxel: the mean over the records of its 3×3×3
 * neighbourhood (gb_gbgi_neighbour_key; the voxels that exist, share its split flag and see the
 * light as it does (gb_gbgi_lit_agree), each weighing its record count, in a fixed order) and,
 * weighted by gb_gbgi_ring_weight, of the ring around it (unless GB_GBGI_NO_RING), each
 * neighbour's sums turned into the voxel's normal frame (gb_vec3_rotate_between), or of the
 * voxel alone with GB_GBGI_SHARP_INDIRECT; plus the voxel's own light found through refracting
 * chains (ge). They stay apart from the direct ones: the gather
 * clamps each at the pixel's normal on its own, so that indirect light from beyond a pixel's
 * horizon (a neighbour's on a bump) cannot cancel direct light it sees. Reads: gi (sums,
 * counts, split flags), the voxel table (vtable, vslot_ids; mask vmask), vkeys and the voxels'
 * normals. Writes: gs[3v .. 3v + 2] of its own voxel only. */
__kernel void gb_gbgi_smooth(const __global float4 *gi, const __global float4 *gc, const __global float4 *ge,
                             const __global ulong *vkeys,
                             const __global ulong *vtable, const __global uint *vslot_ids,
                             const __global float *vox_n, const __global float *vox_o, __global float4 *gs,
                             uint vmask, gb_gbgi_params p)
{
    uint v = get_global_id(0);
    if (v >= p.num_voxels)
        return;
    float4 s0 = gi[3 * v], s1 = gi[3 * v + 1], s2 = gi[3 * v + 2], sc = gc[v];
    float cnt = s0.w;
    if (!(p.flags & GB_GBGI_SHARP_INDIRECT)) {
        ulong k = vkeys[v];
        s0 = (float4)(0.0f);
        s1 = s0;
        s2 = s0;
        sc = s0;
        gb_vec3 n = ld3(vox_n, v);
        float o = vox_o[v];
        /* The 3x3x3 cells, x fastest. Three loops, not one over c = 0..26 with c % 3 and c / 3:
         * clang makes that division and remainder one (a freeze instruction, which Oclgrind's
         * --uninitialized check cannot run). */
        for (int dz = -1; dz <= 1; dz++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++)
                    if (gb_gbgi_slab_cell(dx, dy, dz, n, o))
                        add_neighbour(gi, gc, vtable, vslot_ids, vmask, vox_n, k, v, dx, dy, dz, &s0, &s1, &s2,
                                      &sc);
        if (!(p.flags & GB_GBGI_NO_RING)) {
            float4 t0 = (float4)(0.0f), t1 = t0, t2 = t0, tc = t0;
            for (int c = 0; c < GB_GBGI_RING_CELLS; c++) {
                int dx, dy, dz;
                gb_gbgi_ring_cell(c, &dx, &dy, &dz);
                if (gb_gbgi_slab_cell(dx, dy, dz, n, o))
                    add_neighbour(gi, gc, vtable, vslot_ids, vmask, vox_n, k, v, dx, dy, dz, &t0, &t1, &t2, &tc);
            }
            float w = gb_gbgi_ring_weight(p.ring_z2, s0.w, gb_vec3_luminance(gb_v3(sc.x, sc.y, sc.z)), sc.w, t0.w,
                                          gb_vec3_luminance(gb_v3(tc.x, tc.y, tc.z)), tc.w);
            if (w > 0.0f) {
                s0 += t0 * w;
                s1 += t1 * w;
                s2 += t2 * w;
                sc += tc * w;
            }
        }
        cnt = s0.w;
    }
    float inv = cnt > 0.0f ? 1.0f / cnt : 0.0f, inv_own = 1.0f / gi[3 * v].w;
    gb_vec3 nv = ld3(vox_n, v);
    /* Plus the emission the voxel's own continuations found (not averaged over the neighbours:
     * it is as sharp as direct light, a caustic, a lamp's edge). */
    gs[3 * v] = indirect_vector(s0, sc.x, nv, inv) + indirect_vector(ge[3 * v], ge[3 * v].w, nv, inv_own);
    gs[3 * v + 1] = indirect_vector(s1, sc.y, nv, inv) + indirect_vector(ge[3 * v + 1], ge[3 * v + 1].w, nv, inv_own);
    gs[3 * v + 2] = indirect_vector(s2, sc.z, nv, inv) + indirect_vector(ge[3 * v + 2], ge[3 * v + 2].w, nv, inv_own);
}

/* The irradiance vectors at pos through the tent filter (gb_gbgi_tent_corners) over the voxels
 * that exist, share v's split flag (g.w) and see the light as v does (gb_gbgi_lit_agree on the
 * counts in gi), renormalised; v's own under the box filter: the direct ones g (3 float4: R, G,
 * B) into d[0..2], the indirect ones gs, turned into v's normal frame, into e[0..2]. As
 * irradiance_at_pos in graph_host.c. */
GB_FN void irradiance_filtered(const __global float4 *g, const __global float4 *gs, const __global float4 *gi,
                               const __global ulong *vkeys, const __global ulong *vtable,
                               const __global uint *vslot_ids, const __global float *vox_n, uint vmask,
                               const gb_gbgi_params *p, gb_vec3 pos, gb_vec3 n, uint mat, uint v, gb_vec3 *d,
                               float4 *e)
{
    for (int c = 0; c < 3; c++) {
        d[c] = ld4(g, 3 * v + c);
        e[c] = gs[3 * v + c];
    }
    ulong keys[8];
    float w[8];
    if ((p->flags & GB_GBGI_BOX_FILTER) || !gb_gbgi_tent_corners(p, pos, n, mat, keys, w))
        return;
    /* A refined voxel (not among the corners, which are at the unrefined level) keeps its own. */
    int own = 0;
    for (int c = 0; c < 8; c++)
        own |= keys[c] == vkeys[v];
    if (!own)
        return;
    float flag = g[3 * v].w, wsum = 0.0f;
    gb_vec3 ad[3] = {gb_v3s(0.0f), gb_v3s(0.0f), gb_v3s(0.0f)};
    float4 ae[3] = {(float4)(0.0f), (float4)(0.0f), (float4)(0.0f)};
    for (int c = 0; c < 8; c++) {
        uint slot = keys[c] == GB_KEY_EMPTY ? GB_ID_NONE : gb_hash_find_key(vtable, vmask, keys[c]);
        uint u = slot == GB_ID_NONE ? GB_ID_NONE : vslot_ids[slot];
        if (u == GB_ID_NONE || g[3 * u].w != flag ||
            !gb_gbgi_lit_agree(gi[3 * v].w, gi[3 * v + 2].w, gi[3 * u].w, gi[3 * u + 2].w))
            continue;
        for (int k = 0; k < 3; k++) {
            ad[k] = gb_vec3_add(ad[k], gb_vec3_scale(ld4(g, 3 * u + k), w[c]));
            ae[k] += rotated(gs[3 * u + k], vox_n, u, v) * w[c];
        }
        wsum += w[c];
    }
    if (wsum > 0.0f)
        for (int k = 0; k < 3; k++) {
            d[k] = gb_vec3_scale(ad[k], 1.0f / wsum);
            e[k] = ae[k] / wsum;
        }
}

/* DESIGN §6, once per pixel sample j whose first non-specular vertex x is record r in voxel v:
 *   C = T_chain · 1/M Σ_{i ∈ subset(v)} [ f_x(ω_o, ω_L,i)|cos_x|·Ll_i
 *                                        + f_x(ω_o, ω_B,i)|cos_x|/q_B,i·(Eb_i + T_i·L[node_i]) ]
 * with f_x the exact BSDF of the sample (its own textures and normal) and a stratified subset
 * of M = min(N, gather_m) of the voxel's N records (all of them when N ≤ gather_m).
 * Work-item j handles sample j, in sample order: its own fields (first, chain, sbsdf and its
 * record's, which pass 1 wrote in sample order) stream, while the voxel data it reads (g, the
 * tent's neighbours, the voxel's records in CSR order) are shared by the samples of nearby
 * pixels. Grouping the samples by voxel instead (a CSR of samples) made every sample's own
 * fields a cache miss: the gather was 1.4× slower on PoCL. A camera-only sample
 * (GB_SAMPLE_QUERY | q) reads its normal, ω_o and voxel from the q_* arrays; when its voxel
 * holds no record, out[j].w = 1 asks the host to use its path sample's colour instead.
 * Irradiance vectors come through the tent filter over the voxel table (vtable, vslot_ids;
 * mask vmask) at the sample's position, the direct (g) and the indirect ones (gs) each clamped
 * at the sample's normal. Reads: samples, the permuted records, l, g, gs, the voxels' normals.
 * Writes: out[j] for the samples with a record (the host zeroes out). */
__kernel void gb_gbgi_gather(const __global uint *first, const __global float *chain,
                             const __global gb_bsdf *sbsdf, const __global uint *rec_voxel,
                             const __global uint *vox_off, const __global uint *n_oct, const __global uint *wo_oct,
                             const __global uint *q_voxel, const __global uint *q_noct, const __global uint *q_wooct,
                             const __global uint *p_wl, const __global float *p_ll, const __global uint *p_wb,
                             const __global float *p_iqb, const __global half *p_ebtb,
                             const __global uint *p_node, const __global float4 *l, const __global float4 *g,
                             const __global float4 *gs, const __global float4 *gi, const __global float *vox_n,
                             const __global float *pos, const __global uint *mat, const __global float *q_pos,
                             const __global uint *q_mat, const __global ulong *vkeys, const __global ulong *vtable,
                             const __global uint *vslot_ids, __global float4 *out, uint vmask, gb_gbgi_params p)
{
    uint j = get_global_id(0);
    if (j >= p.num_samples)
        return;
    uint r = first[j], q = r & ~GB_SAMPLE_QUERY;
    if (r == GB_ID_NONE)
        return;
    int query = (r & GB_SAMPLE_QUERY) != 0u;
    uint v = query ? q_voxel[q] : rec_voxel[r];
    if (v == GB_ID_NONE) {
        out[j] = (float4)(0.0f, 0.0f, 0.0f, 1.0f);
        return;
    }
    gb_vec3 nx = gb_oct_decode(query ? q_noct[q] : n_oct[r]);
    gb_bsdf fx = sbsdf[j];
    gb_vec3 tc = ld3(chain, j);
    gb_vec3 gd[3] = {gb_v3s(0.0f), gb_v3s(0.0f), gb_v3s(0.0f)};
    float4 ge[3] = {(float4)(0.0f), (float4)(0.0f), (float4)(0.0f)};
    /* The filtered irradiance vectors, where they are used: Lambert samples, split voxels. */
    if (!(p.flags & GB_GBGI_EXACT_GATHER) && ((fx.flags & GB_BSDF_LAMBERT) || g[3 * v].w != 0.0f))
        irradiance_filtered(g, gs, gi, vkeys, vtable, vslot_ids, vox_n, vmask, &p,
                            query ? ld3(q_pos, q) : ld3(pos, r), nx, (query ? q_mat[q] : mat[r]) & GB_REC_MAT_MASK,
                            v, gd, ge);
    if ((fx.flags & GB_BSDF_LAMBERT) && !(p.flags & GB_GBGI_EXACT_GATHER)) {
        /* Linear gather: ρ/π · max(0, n_x · G_c) over all the voxel's samples. */
        gb_vec3 e = gb_vec3_add(gb_irradiance_at(nx, gd[0], gd[1], gd[2]), indirect_at(nx, ge));
        gb_vec3 c = gb_vec3_mul(gb_vec3_mul(e, gb_vec3_scale(fx.base_color, GB_INV_PI)), tc);
        out[j] = to4(c, 0.0f);
        return;
    }
    gb_frame f = gb_frame_from_normal(nx);
    gb_vec3 wo = gb_frame_to_local(f, gb_oct_decode(query ? q_wooct[q] : wo_oct[r]));
    gb_bsdf_wo fwo = eval_prep(&fx, wo);
    uint a = vox_off[v], nrec = vox_off[v + 1] - a;
    uint m = (p.gather_m != 0u && p.gather_m < nrec) ? p.gather_m : nrec;
    gb_vec3 cd = gb_v3s(0.0f);
    int diffuse = 1;
#ifndef GB_LAMBERT_ONLY
    if (g[3 * v].w != 0.0f && !(fx.flags & GB_BSDF_LAMBERT)) {
        /* Split gather of a mostly diffuse voxel: the diffuse lobe, base/π · w·g(μo)/G ·
         * max(0, n_x · G') over all N samples, then the glossy lobe alone over a few. */
        gb_vec3 e = gb_vec3_add(gb_irradiance_at(nx, gd[0], gd[1], gd[2]), indirect_at(nx, ge));
        cd = gb_vec3_mul(e, gb_vec3_scale(fx.base_color, gb_split_diffuse_kd(&fwo)));
        diffuse = 0;
        m = gb_split_gather_m(m);
    }
#endif
    gb_rng rng = gb_rng_init(((ulong)p.seed_hi << 32 | p.seed_lo) ^ 0x5bd1e995UL, j, 0x9a7eu);
    float u = gb_rng_float(&rng);
    gb_vec3 c = gb_v3s(0.0f);
    for (uint q = 0u; q < m; q++) {
        uint kk = m == nrec ? q : (uint)(((float)q + u) * (float)nrec / (float)m);
        if (kk >= nrec)
            kk = nrec - 1u;
        uint i = a + kk;
        gb_vec3 wl = gb_frame_to_local(f, gb_oct_decode(p_wl[i]));
        gb_vec3 wb = gb_frame_to_local(f, gb_oct_decode(p_wb[i]));
        gb_vec3 fl = eval_f(&fx, &fwo, wl, diffuse);
        c = gb_vec3_add(c, gb_vec3_scale(gb_vec3_mul(fl, ld3(p_ll, i)), gb_fabsf(wl.z)));
        gb_vec3 fbv = gb_vec3_scale(eval_f(&fx, &fwo, wb, diffuse), gb_reuse_cos_over_q(gb_fabsf(wb.z), p_iqb[i]));
        gb_vec3 in = ld_eb(p_ebtb, i, p.eb_scale);
        uint node = p_node[i];
        if (node != GB_ID_NONE)
            in = gb_vec3_add(in, gb_vec3_mul(ld_tb(p_ebtb, i, p.tb_scale), ld4(l, node)));
        c = gb_vec3_add(c, gb_vec3_mul(fbv, in));
    }
    c = gb_vec3_mul(gb_vec3_add(cd, gb_vec3_scale(c, 1.0f / (float)m)), tc);
    out[j] = to4(c, 0.0f);
}
