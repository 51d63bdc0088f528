/* SPDX-License-Identifier: MIT */
/* The depth-sliced transfer on the device (DESIGN §5): the weights D and W of every node, the
 * energy bound on the operator's rows, and one depth slice.
 * Part of the gbgi program (gbgi/gbgi.cl), and builds on its own
 * (tests/test_kernels_build.c). */
#pragma OPENCL FP_CONTRACT OFF
#include "common/bsdf.h"
#include "common/material.h"
#include "common/pack.h"
#include "common/sampling.h"
#include "common/vec.h"
#include "gbgi/bins.h"
#include "gbgi/fields.h"
#include "gbgi/params.h"
#include "gbgi/records.h"
#include "gbgi/shading.h"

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
