/* SPDX-License-Identifier: MIT */
/* CSR by segment (DESIGN §4): a stable LSD radix sort of the items by segment id, so that each
 * segment lists its items in item order and later sums over a segment run in record order
 * whatever the schedule; no atomics (integer or float) decide any result. A pass is
 * gb_radix_hist, an exclusive scan of the histograms (graph/scan.cl) and gb_radix_scatter;
 * passes cover the bits of num_segments, 8 at a time; gb_radix_offsets then reads the segment
 * starts off the sorted keys. Every kernel streams: each work-item reads its chunk in order and
 * writes at most 2^bits output streams. */
#include "common/layout.h"
#include "common/pack.h"

/* The sort key of item i in a radix pass: the segment id on the first pass (GB_ID_NONE, and an
 * id out of range, which also sets status GB_KERR_BAD_INDEX, sort last as p.num_segments), the
 * previous pass's output after. */
GB_FN uint gb_radix_key(const __global uint *keys, uint i, gb_radix_params p, __global uint *status)
{
    uint k = keys[i];
    if (!(p.flags & GB_RADIX_FIRST))
        return k;
    if (k == GB_ID_NONE)
        return p.num_segments;
    if (k >= p.num_segments) {
        atomic_cmpxchg(status, GB_KERR_OK, GB_KERR_BAD_INDEX);
        return p.num_segments;
    }
    return k;
}

/* Reads: keys of chunk t. Writes: hist[d * p.tiles + t] = items of the chunk whose digit is d
 * (digit-major, so that one exclusive scan of hist gives every chunk its place per digit). */
__kernel void gb_radix_hist(const __global uint *keys, __global uint *hist, gb_radix_params p, __global uint *status)
{
    uint t = get_global_id(0);
    if (t >= p.tiles)
        return;
    uint count[1u << GB_RADIX_MAX_BITS];
    uint radix = 1u << p.bits, mask = radix - 1u;
    for (uint d = 0; d < radix; d++)
        count[d] = 0;
    uint b = t * p.chunk, e = min(b + p.chunk, p.n);
    for (uint i = b; i < e; i++)
        count[(gb_radix_key(keys, i, p, status) >> p.shift) & mask]++;
    for (uint d = 0; d < radix; d++)
        hist[d * p.tiles + t] = count[d];
}

/* Reads: keys_in, vals_in (ignored on the first pass, whose values are the item indices), and
 * offs, the exclusive scan of gb_radix_hist. Writes: keys_out and vals_out, the chunk's items
 * moved to their digit's place in order: a stable pass, so after the last one every segment
 * lists its items in item order, whatever the device's schedule. */
__kernel void gb_radix_scatter(const __global uint *keys_in, const __global uint *vals_in, const __global uint *offs,
                               __global uint *keys_out, __global uint *vals_out, gb_radix_params p,
                               __global uint *status)
{
    uint t = get_global_id(0);
    if (t >= p.tiles)
        return;
    uint pos[1u << GB_RADIX_MAX_BITS];
    uint radix = 1u << p.bits, mask = radix - 1u;
    for (uint d = 0; d < radix; d++)
        pos[d] = offs[d * p.tiles + t];
    uint b = t * p.chunk, e = min(b + p.chunk, p.n);
    for (uint i = b; i < e; i++) {
        uint k = gb_radix_key(keys_in, i, p, status);
        uint q = pos[(k >> p.shift) & mask]++;
        keys_out[q] = k;
        vals_out[q] = (p.flags & GB_RADIX_FIRST) ? i : vals_in[i];
    }
}

/* Reads: keys[0..p.n), sorted. Writes: offsets[s] for s = 0..p.num_segments, the first position
 * whose key is >= s; work-item k (0..p.n) writes the segments in (keys[k-1], keys[k]], so every
 * entry is written once and the items without a segment (key num_segments) come after
 * offsets[num_segments]. */
__kernel void gb_radix_offsets(const __global uint *keys, __global uint *offsets, gb_radix_params p)
{
    uint k = get_global_id(0);
    if (k > p.n)
        return;
    uint lo = k == 0 ? 0u : keys[k - 1u] + 1u;
    uint hi = k == p.n ? p.num_segments : keys[k];
    for (uint s = lo; s <= hi; s++)
        offsets[s] = k;
}

/* Reads: in (p.num_channels 32-bit words per item), items[0..p.n). Writes: out[k] = in[items[k]]
 * word by word: puts per-item arrays (edge targets, weights) into CSR order. */
__kernel void gb_csr_permute(const __global uint *in, const __global uint *items, __global uint *out,
                             gb_graph_params p)
{
    uint k = get_global_id(0);
    if (k >= p.n)
        return;
    uint w = p.num_channels, src = items[k];
    for (uint c = 0; c < w; c++)
        out[k * w + c] = in[src * w + c];
}
