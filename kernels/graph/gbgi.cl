/* SPDX-License-Identifier: MIT */
/* The gbgi round on the device (DESIGN §4–§6): voxel keys, voxel statistics and direction bins,
 * continuation targets, transfer weights, depth-sliced transfer and the primary gather. The
 * hashing, scans and CSR builds between them are graph/graph.cl's, included at the end so that
 * one program build serves a render. Feature options:
 *   -DGB_LAMBERT_ONLY  every material of the scene is pure Lambert: f = base/π, one bin per
 *                      voxel, and the full glTF BSDF is not compiled. */
#pragma OPENCL FP_CONTRACT OFF
#include "common/bsdf.h"
#include "common/gbgi.h"
#include "common/hash.h"
#include "common/layout.h"
#include "common/material.h"
#include "common/pack.h"
#include "common/rng.h"
#include "common/sampling.h"
#include "common/vec.h"

/* Reads a record position / RGB triple. */
GB_FN gb_vec3 ld3(const __global float *a, uint i) { return gb_v3(a[3 * i], a[3 * i + 1], a[3 * i + 2]); }
/* Eb and T of record i, stored together as 6 halves (12 bytes: three words, so that the CSR
 * permutation moves them like any other field), each scaled by its round-wide factor. */
GB_FN gb_vec3 ld_eb(const __global half *a, uint i, float s)
{
    return gb_v3(vload_half(6 * i, a) * s, vload_half(6 * i + 1, a) * s, vload_half(6 * i + 2, a) * s);
}
GB_FN gb_vec3 ld_tb(const __global half *a, uint i, float s)
{
    return gb_v3(vload_half(6 * i + 3, a) * s, vload_half(6 * i + 4, a) * s, vload_half(6 * i + 5, a) * s);
}
GB_FN gb_vec3 ld4(const __global float4 *a, uint i)
{
    float4 v = a[i];
    return gb_v3(v.x, v.y, v.z);
}
/* (v, w) as a float4, to store. A function, out of line under Oclgrind (GB_FN): Oclgrind turns
 * the store of a vector built lane by lane into a store of the vector it started from (its
 * lanes undefined) and stores of the lanes, and its --uninitialized check reports the first. */
GB_FN float4 to4(gb_vec3 v, float w) { return (float4)(v.x, v.y, v.z, w); }

/* A voxel's representative BSDF (DESIGN §5): its material with the mean albedo of its records
 * (textures included) as base colour. */
GB_FN gb_bsdf material_bsdf(const __global gb_material *m, gb_vec3 albedo)
{
    return gb_bsdf_make(albedo, m->metallic, m->roughness,
                        gb_v3(m->specular_color[0], m->specular_color[1], m->specular_color[2]), m->specular,
                        m->transmission, m->ior, m->flags);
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

/* Reads: pos, n_oct, mat of every record. Writes: keys[i] (DESIGN §4 packing) or GB_KEY_EMPTY
 * with status GB_KERR_KEY_RANGE when the point is outside the key's range. With oct
 * (not NULL), also each record's byte for the refinement test and the irradiance kernel. */
__kernel void gb_gbgi_keys(const __global float *pos, const __global uint *n_oct, const __global uint *mat,
                           __global ulong *keys, gb_gbgi_params p, __global uint *status,
                           const __global float *ll, __global uchar *oct)
{
    uint i = get_global_id(0);
    if (i >= p.num_records)
        return;
    uint o;
    ulong k = gb_gbgi_voxel_key_octant(&p, ld3(pos, i), gb_oct_decode(n_oct[i]), mat[i] & GB_REC_MAT_MASK, 0u, &o);
    if (k == GB_KEY_EMPTY)
        atomic_cmpxchg(status, GB_KERR_OK, GB_KERR_KEY_RANGE);
    keys[i] = k;
    /* For the refinement test (oct not NULL): the record's octant, bit 3 when it is lit, bit 4
     * (GB_OCT_DIRECT) when its own light sample is, bit 5 (GB_OCT_NEAR) when its continuation
     * hit a surface within a cell, bit 6 (GB_OCT_CHAIN, for gb_gbgi_irradiance) when it found
     * light through a chain that refracted. */
    if (oct)
        oct[i] = (uchar)(o | (gb_gbgi_record_lit(ll, mat, i, p.num_records) ? GB_OCT_LIT : 0u) |
                         (gb_gbgi_record_direct(ll, i) ? GB_OCT_DIRECT : 0u) |
                         (gb_gbgi_record_near(&p, pos, mat, i, p.num_records, k) ? GB_OCT_NEAR : 0u) |
                         ((mat[i] & GB_REC_CHAIN_EMIT) ? GB_OCT_CHAIN : 0u) |
                         ((mat[i] & GB_REC_WIDE_LIGHT) ? GB_OCT_WIDE : 0u));
}

/* Refinement counts (gb_gbgi_refine_voxel): per record, one more in its voxel's octant (low 32
 * bits of cnt[16v + k]) and, when it is lit, one more lit there (high 32 bits), one 64-bit
 * integer atomic per record, and in one more atomic one more directly lit (low 32 bits of
 * cnt[16v + 8 + k]) and one more near (high 32 bits) when it is, so the counts do not depend
 * on the order. Reads: rec_voxel, oct (gb_gbgi_keys). Writes: cnt (zeroed
 * by the host). */
__kernel void gb_gbgi_refine_count(const __global uint *rec_voxel, const __global uchar *oct,
                                   __global ulong *cnt, gb_gbgi_params p)
{
    uint i = get_global_id(0);
    if (i >= p.num_records)
        return;
    uint o = oct[i], v = rec_voxel[i];
    atom_add(&cnt[16 * v + (o & 7u)], 1UL + ((ulong)((o & GB_OCT_LIT) != 0u) << 32));
    if (o & (GB_OCT_DIRECT | GB_OCT_NEAR))
        atom_add(&cnt[16 * v + 8 + (o & 7u)], (ulong)((o & GB_OCT_DIRECT) != 0u) + ((ulong)((o & GB_OCT_NEAR) != 0u) << 32));
}

/* The test per voxel (gb_gbgi_refine_voxel): split[v] = 1 when its octants disagree; status[0]
 * counts such voxels.
 * Reads: cnt. Writes: split[0..num_voxels), status[0]. */
__kernel void gb_gbgi_refine_flags(const __global ulong *cnt, __global uchar *split, __global uint *status,
                                   gb_gbgi_params p)
{
    uint v = get_global_id(0);
    if (v >= p.num_voxels)
        return;
    uint c[8], l[8], d[8], nr[8];
    for (int k = 0; k < 8; k++) {
        ulong x = cnt[16 * v + k];
        c[k] = (uint)x;
        l[k] = (uint)(x >> 32);
        d[k] = (uint)cnt[16 * v + 8 + k];
        nr[k] = (uint)(cnt[16 * v + 8 + k] >> 32);
    }
    int s = gb_gbgi_refine_voxel(c, l, d, nr);
    split[v] = (uchar)s;
    if (s)
        atomic_inc(status);
}

/* Refined keys: a record of a split voxel gets its key p.refine levels finer (unless that key is
 * out of range), and status[1] counts them. Reads: pos, n_oct, mat, rec_voxel, split. Writes:
 * keys (in place), status[1]. */
__kernel void gb_gbgi_refine_keys(const __global float *pos, const __global uint *n_oct, const __global uint *mat,
                                  const __global uint *rec_voxel, const __global uchar *split,
                                  __global ulong *keys, __global uint *status, gb_gbgi_params p)
{
    uint i = get_global_id(0);
    if (i >= p.num_records || !split[rec_voxel[i]])
        return;
    ulong key = gb_gbgi_voxel_key_refined(&p, ld3(pos, i), gb_oct_decode(n_oct[i]), mat[i] & GB_REC_MAT_MASK,
                                          p.refine);
    if (key != GB_KEY_EMPTY) {
        keys[i] = key;
        atomic_inc(&status[1]);
    }
}

/* Reads: the voxel CSR (vox_off, vox_recs: records of voxel v in record order), n_oct, albedo,
 * the voxels' dense keys and the materials. Writes per voxel: the mean shading normal and the
 * mean albedo (summed in record order), k (k×k direction bins, common/gbgi.h) and nb = k². */
__kernel void gb_gbgi_voxel_info(const __global uint *vox_off, const __global uint *vox_recs,
                                 const __global uint *n_oct, const __global uint *albedo, const __global float *pos,
                                 const __global ulong *vkeys, const __global gb_material *materials,
                                 __global float *vox_n, __global float *vox_o, __global float *vox_alb,
                                 __global uint *vox_k, __global uint *vox_nb, gb_gbgi_params p)
{
    uint v = get_global_id(0);
    if (v >= p.num_voxels)
        return;
    uint a = vox_off[v], b = vox_off[v + 1];
    gb_vec3 n = gb_v3s(0.0f), alb = gb_v3s(0.0f);
    for (uint q = a; q < b; q++) {
        n = gb_vec3_add(n, gb_oct_decode(n_oct[vox_recs[q]]));
        alb = gb_vec3_add(alb, gb_albedo_unpack(albedo[vox_recs[q]]));
    }
    alb = gb_vec3_scale(alb, 1.0f / (float)(b - a));
    vox_alb[3 * v] = alb.x;
    vox_alb[3 * v + 1] = alb.y;
    vox_alb[3 * v + 2] = alb.z;
    float len = gb_vec3_length(n);
    n = len > 0.0f ? gb_vec3_scale(n, 1.0f / len) : gb_oct_decode(n_oct[vox_recs[a]]);
    vox_n[3 * v] = n.x;
    vox_n[3 * v + 1] = n.y;
    vox_n[3 * v + 2] = n.z;
    float o = 0.0f;
    for (uint q = a; q < b; q++)
        o += gb_gbgi_plane_offset(&p, vkeys[v], ld3(pos, vox_recs[q]), n);
    vox_o[v] = o / (float)(b - a);
    uint m = gb_voxel_key_material(vkeys[v]);
    uint k = 1u;
#ifndef GB_LAMBERT_ONLY
    if (m < p.num_materials) {
        gb_bsdf fb = material_bsdf(&materials[m], alb);
        k = gb_bins_k(&fb);
    }
#endif
    vox_k[v] = k;
    vox_nb[v] = k * k;
}

/* Reads: mat (HAS_NEXT), wb_oct, rec_voxel, the voxels' normals, k and node offsets. Writes:
 * rec_node[i] = the node (voxel, bin) of record i+1's voxel that faces back toward record i,
 * or GB_ID_NONE when the continuation reached no record. */
__kernel void gb_gbgi_rec_node(const __global uint *mat, const __global uint *wb_oct, const __global uint *rec_voxel,
                               const __global float *vox_n, const __global uint *vox_k,
                               const __global uint *node_off, __global uint *rec_node, gb_gbgi_params p)
{
    uint i = get_global_id(0);
    if (i >= p.num_records)
        return;
    uint node = GB_ID_NONE;
    if ((mat[i] & GB_REC_HAS_NEXT) && i + 1u < p.num_records) {
        uint u = rec_voxel[i + 1u];
        gb_frame f = gb_frame_from_normal(ld3(vox_n, u));
        gb_vec3 back = gb_frame_to_local(f, gb_vec3_neg(gb_oct_decode(wb_oct[i])));
        node = node_off[u] + gb_bin_index(back, vox_k[u]);
    }
    rec_node[i] = node;
}

/* Reads: the dense edge keys in CSR order (elist[pos] = edge id). Writes per CSR position:
 * pos_dst (target node), pos_wn (bins of the source voxel: the weights the position owns), and
 * edge_pos[e] = its position. */
__kernel void gb_gbgi_edge_layout(const __global ulong *ekeys, const __global uint *elist,
                                  const __global uint *vox_nb, __global uint *pos_dst, __global uint *pos_wn,
                                  __global uint *edge_pos, gb_gbgi_params p)
{
    uint q = get_global_id(0);
    if (q >= p.num_edges)
        return;
    uint e = elist[q];
    ulong k = ekeys[e];
    pos_dst[q] = gb_edge_key_dst(k);
    pos_wn[q] = vox_nb[gb_edge_key_src(k)];
    edge_pos[e] = q;
}

/* The record fields that the weights, irradiance and gather kernels read, put into voxel (CSR)
 * order in one pass: p_x[q] = x[vox_recs[q]] for wl_oct, ll (3 floats), wb_oct, inv_qb, ebtb
 * (3 words), rec_node and rec_edge. Reads: vox_recs and the fields. Writes: the p_* arrays. */
__kernel void gb_gbgi_permute(const __global uint *vox_recs, const __global uint *wl_oct, const __global float *ll,
                              const __global uint *wb_oct, const __global float *inv_qb,
                              const __global uint *ebtb, const __global uint *rec_node,
                              const __global uint *rec_edge, const __global uint *n_oct, __global uint *p_wl,
                              __global float *p_ll, __global uint *p_wb, __global float *p_iqb,
                              __global uint *p_ebtb, __global uint *p_node, __global uint *p_edge,
                              __global uint *p_n, gb_gbgi_params p)
{
    uint q = get_global_id(0);
    if (q >= p.num_records)
        return;
    uint i = vox_recs[q];
    p_wl[q] = wl_oct[i];
    p_ll[3 * q] = ll[3 * i];
    p_ll[3 * q + 1] = ll[3 * i + 1];
    p_ll[3 * q + 2] = ll[3 * i + 2];
    p_wb[q] = wb_oct[i];
    p_iqb[q] = inv_qb[i];
    p_ebtb[3 * q] = ebtb[3 * i];
    p_ebtb[3 * q + 1] = ebtb[3 * i + 1];
    p_ebtb[3 * q + 2] = ebtb[3 * i + 2];
    p_node[q] = rec_node[i];
    p_edge[q] = rec_edge[i];
    p_n[q] = n_oct[i];
}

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

/* Writes node_voxel[node] = v for each node of voxel v. */
__kernel void gb_gbgi_node_voxel(const __global uint *node_off, __global uint *node_voxel, gb_gbgi_params p)
{
    uint v = get_global_id(0);
    if (v >= p.num_voxels)
        return;
    for (uint n = node_off[v]; n < node_off[v + 1]; n++)
        node_voxel[n] = v;
}

/* DESIGN §5, once per node (v, b): with the voxel's representative BSDF f_v (its material and
 * mean albedo) at the bin's centre direction ω_b (in the frame of the voxel's mean normal), each
 * record i evaluated in the frame of its own normal, so that its samples keep their own
 * hemisphere (in the mean normal's frame, a record on a bump's flank loses the part of its
 * hemisphere below the mean's horizon: mesh_100k's voxels were darker than their records),
 *   D[v,b]  = 1/N Σ_i f_v(ω_b, ω_L,i)|cos|·Ll_i + f_v(ω_b, ω_B,i)|cos|/q_B,i · Eb_i
 *   W[e,b] += 1/N f_v(ω_b, ω_B,i)|cos|/q_B,i · T_i      for the edge e of record i.
 * Reads: the record fields permuted into voxel (CSR) order, so that voxel v's records are the
 * contiguous range vox_off[v] .. vox_off[v+1] in record order (p_ebtb: Eb and T as 6 halves),
 * edge_pos, w_off, p_n (the records' normals). Writes: d[node], w (zeroed by the host). Each
 * work-item owns its bin b of every edge of v and sums in record order: no atomics,
 * deterministic. */
__kernel void gb_gbgi_weights(const __global uint *node_voxel, const __global uint *node_off,
                              const __global uint *vox_off, const __global float *vox_n,
                              const __global float *vox_alb, const __global uint *vox_k,
                              const __global ulong *vkeys, const __global gb_material *materials,
                              const __global uint *p_wl, const __global float *p_ll, const __global uint *p_wb,
                              const __global float *p_iqb, const __global half *p_ebtb,
                              const __global uint *p_edge, const __global uint *edge_pos,
                              const __global uint *w_off, const __global uint *p_n, __global float4 *w,
                              __global float4 *d, gb_gbgi_params p)
{
    uint node = get_global_id(0);
    if (node >= p.num_nodes)
        return;
    uint v = node_voxel[node], b = node - node_off[v], k = vox_k[v];
    uint a = vox_off[v], z = vox_off[v + 1];
    float inv_n = 1.0f / (float)(z - a);
    uint m = gb_voxel_key_material(vkeys[v]);
    gb_bsdf fb = material_bsdf(&materials[m < p.num_materials ? m : 0u], ld3(vox_alb, v));
    gb_vec3 wo_w = gb_frame_to_world(gb_frame_from_normal(ld3(vox_n, v)), gb_bin_center(b, k));
    gb_vec3 dsum = gb_v3s(0.0f);
    uint code = 0u;
    gb_frame f;
    gb_bsdf_wo fwo;
    for (uint q = a; q < z; q++) {
        uint nc = p_n[q];
        if (q == a || nc != code) { /* a new normal (once on a flat surface) */
            code = nc;
            f = gb_frame_from_normal(gb_oct_decode(nc));
            fwo = eval_prep(&fb, gb_frame_to_local(f, wo_w));
        }
        gb_vec3 wl = gb_frame_to_local(f, gb_oct_decode(p_wl[q]));
        gb_vec3 wb = gb_frame_to_local(f, gb_oct_decode(p_wb[q]));
        gb_vec3 fl = eval_f(&fb, &fwo, wl, 1);
        gb_vec3 fbv = gb_vec3_scale(eval_f(&fb, &fwo, wb, 1), gb_reuse_cos_over_q(gb_fabsf(wb.z), p_iqb[q]));
        dsum = gb_vec3_add(dsum, gb_vec3_scale(gb_vec3_mul(fl, ld3(p_ll, q)), gb_fabsf(wl.z)));
        dsum = gb_vec3_add(dsum, gb_vec3_mul(fbv, ld_eb(p_ebtb, q, p.eb_scale)));
        uint e = p_edge[q];
        if (e != GB_ID_NONE) {
            uint wi = w_off[edge_pos[e]] + b;
            gb_vec3 add = gb_vec3_scale(gb_vec3_mul(fbv, ld_tb(p_ebtb, q, p.tb_scale)), inv_n);
            w[wi] += (float4)(add.x, add.y, add.z, 0.0f);
        }
    }
    d[node] = to4(gb_vec3_scale(dsum, inv_n), 0.0f);
}

/* Energy bound, once per node (v, b): a row of the transfer operator sums to at most 1 per
 * channel for any energy-conserving BSDF; a noisy estimate above it is scaled back to 1, so
 * that the depth slices can never grow. Reads and writes w (the rows of this node's bin). */
__kernel void gb_gbgi_row_clamp(const __global uint *node_voxel, const __global uint *node_off,
                                const __global uint *eoff, const __global uint *w_off, __global float4 *w,
                                gb_gbgi_params p)
{
    uint node = get_global_id(0);
    if (node >= p.num_nodes)
        return;
    uint v = node_voxel[node], b = node - node_off[v];
    float4 sum = (float4)(0.0f);
    for (uint q = eoff[v]; q < eoff[v + 1]; q++)
        sum += w[w_off[q] + b];
    float4 scale = (float4)(sum.x > 1.0f ? 1.0f / sum.x : 1.0f, sum.y > 1.0f ? 1.0f / sum.y : 1.0f,
                            sum.z > 1.0f ? 1.0f / sum.z : 1.0f, 1.0f);
    if (scale.x < 1.0f || scale.y < 1.0f || scale.z < 1.0f)
        for (uint q = eoff[v]; q < eoff[v + 1]; q++)
            w[w_off[q] + b] *= scale;
}

/* One depth slice (DESIGN §5): y[v,b] = Σ_{e∈out(v)} W[e,b]·x[dst(e)]; l += y. Each work-group
 * also writes the sum of its y (RGB summed) to part[group] so that the host can stop early.
 * Reads: node_voxel, node_off, the edge CSR (eoff, pos_dst, w_off, w), x. Writes: y, l, part. */
__kernel void gb_gbgi_transfer(const __global uint *node_voxel, const __global uint *node_off,
                               const __global uint *eoff, const __global uint *pos_dst, const __global uint *w_off,
                               const __global float4 *w, const __global float4 *x, __global float4 *y,
                               __global float4 *l, __global float *part, __local float *scratch, gb_gbgi_params p)
{
    uint node = get_global_id(0), lid = get_local_id(0), ls = get_local_size(0);
    float s = 0.0f;
    if (node < p.num_nodes) {
        uint v = node_voxel[node], b = node - node_off[v];
        float4 acc = (float4)(0.0f);
        for (uint q = eoff[v]; q < eoff[v + 1]; q++)
            acc += w[w_off[q] + b] * x[pos_dst[q]];
        y[node] = acc;
        l[node] += acc;
        s = gb_float4_sum3(acc);
    }
    scratch[lid] = s;
    barrier(CLK_LOCAL_MEM_FENCE);
    /* Tree reduction in a fixed order: the partial sums do not depend on scheduling. */
    for (uint h = ls / 2u; h > 0u; h >>= 1) {
        if (lid < h)
            scratch[lid] += scratch[lid + h];
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (lid == 0u)
        part[get_group_id(0)] = scratch[0];
}

/* Irradiance vectors (common/gbgi.h), once per voxel after the transfer: the direct ones (the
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

/* The graph kernels (hash, scan, CSR, sums, sweep) in the same program. */
#include "graph/graph.cl"
