/* SPDX-License-Identifier: MIT */
/* Voxels on the device (DESIGN §4): the records' keys, the refinement of the voxels whose records
 * disagree about the light, and each voxel's mean normal, albedo and direction bins. The hash
 * insertion and the CSR of records by voxel between them are graph/hash.cl's and graph/csr.cl's.
 * Part of the gbgi program (gbgi/gbgi.cl), and builds on its own
 * (tests/test_kernels_build.c). */
#pragma OPENCL FP_CONTRACT OFF
#include "common/bsdf.h"
#include "common/layout.h"
#include "common/material.h"
#include "common/pack.h"
#include "common/sampling.h"
#include "common/vec.h"
#include "gbgi/bins.h"
#include "gbgi/fields.h"
#include "gbgi/keys.h"
#include "gbgi/params.h"
#include "gbgi/records.h"
#include "gbgi/refine.h"
#include "gbgi/shading.h"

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
 * mean albedo (summed in record order), k (k×k direction bins, gbgi/bins.h) and nb = k². */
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
