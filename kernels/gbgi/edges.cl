/* SPDX-License-Identifier: MIT */
/* Nodes and edges on the device (DESIGN §4–§5): each record's continuation target node, the edge
 * CSR's layout, the records' fields in voxel order and each node's voxel. The edge keys, their
 * hash insertion and the CSR builds are graph/'s (csr.cl, hash.cl).
 * Part of the gbgi program (gbgi/gbgi.cl), and builds on its own
 * (tests/test_kernels_build.c). */
#pragma OPENCL FP_CONTRACT OFF
#include "common/pack.h"
#include "common/sampling.h"
#include "common/vec.h"
#include "gbgi/bins.h"
#include "gbgi/fields.h"
#include "gbgi/params.h"
#include "gbgi/records.h"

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

/* Writes node_voxel[node] = v for each node of voxel v. */
__kernel void gb_gbgi_node_voxel(const __global uint *node_off, __global uint *node_voxel, gb_gbgi_params p)
{
    uint v = get_global_id(0);
    if (v >= p.num_voxels)
        return;
    for (uint n = node_off[v]; n < node_off[v + 1]; n++)
        node_voxel[n] = v;
}
