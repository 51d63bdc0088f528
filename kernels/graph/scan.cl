/* SPDX-License-Identifier: MIT */
/* Work-efficient exclusive prefix sum of uint (reduce, then scan; Blelloch 1990, Merrill & Garland
 * 2016's reduce-then-scan): a tile is get_local_size(0) × GB_SCAN_ITEMS elements; each work-item
 * owns GB_SCAN_ITEMS contiguous elements (read as uint4 vectors), sums them serially, and the
 * work-group scans the partial sums with an up-/down-sweep tree in local memory; the host scans
 * the tile sums recursively. O(n) work, 12 bytes moved per element (read in reduce, read and write
 * in scan; the second read of a work-item's 512 bytes hits its cache). The local size must be a
 * power of two. In-place use (in == out) is allowed: each work-item writes only its own elements,
 * after reading them. */
#include "common/layout.h"
#include "common/vec.h"

#define GB_SCAN_VECS (GB_SCAN_ITEMS / 4u)

/* No vector wider than 128 bits crosses a call (a uint16 return changes the ABI on a target
 * without AVX-512, a uint8 one on a target without AVX): uint4 in and out. */

/* Loads the 4 elements at in + i, zero beyond n. */
uint4 gb_scan_load4(const __global uint *in, uint i, uint n)
{
    if (i + 4u <= n)
        return vload4(0, in + i);
    return (uint4)(i < n ? in[i] : 0u, i + 1u < n ? in[i + 1u] : 0u, i + 2u < n ? in[i + 2u] : 0u,
                   i + 3u < n ? in[i + 3u] : 0u);
}

/* Sum of the GB_SCAN_ITEMS elements from base, zero beyond n. */
uint gb_scan_items_sum(const __global uint *in, uint base, uint n)
{
    uint4 acc = (uint4)(0u);
    if (base + GB_SCAN_ITEMS <= n) {
        for (uint c = 0; c < GB_SCAN_VECS; c++)
            acc += vload4(c, in + base);
    } else {
        for (uint c = 0; c < GB_SCAN_VECS; c++)
            acc += gb_scan_load4(in, base + 4u * c, n);
    }
    return gb_uint4_sum(acc);
}

/* The exclusive prefix sums of the 4 lanes of v, plus run. */
uint4 gb_scan_lanes4(uint4 v, uint run)
{
    uint4 q = v;
    q += (uint4)(0u, q.s012);
    q += (uint4)(0u, 0u, q.s01);
    return q - v + (uint4)(run);
}

/* Reads: in[0..p.n). Writes: sums[g] = sum of tile g. */
__kernel void gb_scan_reduce(const __global uint *in, __global uint *sums, __local uint *part, gb_graph_params p)
{
    uint lid = get_local_id(0), L = get_local_size(0), g = get_group_id(0);
    uint base = (g * L + lid) * GB_SCAN_ITEMS;
    part[lid] = gb_scan_items_sum(in, base, p.n);
    barrier(CLK_LOCAL_MEM_FENCE);
    for (uint off = L >> 1; off > 0; off >>= 1) {
        if (lid < off)
            part[lid] += part[lid + off];
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (lid == 0)
        sums[g] = part[0];
}

/* Reads: in[0..p.n), offsets[g] (exclusive scan of the tile sums; a one-element zero buffer when
 * there is a single tile). Writes: out[i] = offsets[g] + sum of in[tile start .. i), and
 * total[0] = the grand total (written by the last tile). */
__kernel void gb_scan_tile(const __global uint *in, __global uint *out, const __global uint *offsets,
                           __global uint *total, __local uint *part, gb_graph_params p)
{
    uint lid = get_local_id(0), L = get_local_size(0), g = get_group_id(0);
    uint base = (g * L + lid) * GB_SCAN_ITEMS;
    part[lid] = gb_scan_items_sum(in, base, p.n);
    barrier(CLK_LOCAL_MEM_FENCE);
    for (uint d = 1; d < L; d <<= 1) {
        uint idx = (lid + 1u) * 2u * d - 1u;
        if (idx < L)
            part[idx] += part[idx - d];
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    uint tile_sum = part[L - 1u];
    barrier(CLK_LOCAL_MEM_FENCE);
    if (lid == 0)
        part[L - 1u] = 0u;
    barrier(CLK_LOCAL_MEM_FENCE);
    for (uint d = L >> 1; d > 0; d >>= 1) {
        uint idx = (lid + 1u) * 2u * d - 1u;
        if (idx < L) {
            uint t = part[idx - d];
            part[idx - d] = part[idx];
            part[idx] += t;
        }
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    uint tile_offset = offsets[g];
    uint run = part[lid] + tile_offset;
    if (base + GB_SCAN_ITEMS <= p.n) {
        for (uint c = 0; c < GB_SCAN_VECS; c++) {
            uint4 v = vload4(c, in + base);
            vstore4(gb_scan_lanes4(v, run), c, out + base);
            run += v.s0 + v.s1 + v.s2 + v.s3;
        }
    } else {
        for (uint c = 0; c < GB_SCAN_VECS; c++) {
            uint i = base + 4u * c;
            uint4 v = gb_scan_load4(in, i, p.n), r = gb_scan_lanes4(v, run);
            run += v.s0 + v.s1 + v.s2 + v.s3;
            if (i < p.n)
                out[i] = r.s0;
            if (i + 1u < p.n)
                out[i + 1u] = r.s1;
            if (i + 2u < p.n)
                out[i + 2u] = r.s2;
            if (i + 3u < p.n)
                out[i + 3u] = r.s3;
        }
    }
    if (lid == 0 && g == get_num_groups(0) - 1u)
        total[0] = tile_offset + tile_sum;
}
