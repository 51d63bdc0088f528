/* SPDX-License-Identifier: MIT */
/* CSR by segment (DESIGN §4): a stable sort of the items by segment id, so that each segment
 * lists its items in item order and later sums over a segment run in record order whatever the
 * schedule; no atomics (integer or float) decide any result. Two passes over the items, each
 * work-item a serial loop over a part small enough for one core's cache:
 *  1. gb_csr_partition: work-item t sorts chunk t of the items stably by bucket (2^shift
 *     consecutive segment ids) into the chunk's own place in words, one 32-bit word an item
 *     (its key within the bucket and its index within the chunk), and writes where each
 *     bucket's piece starts in it;
 *  2. gb_csr_bucket: work-item b collects bucket b's pieces, chunk by chunk, and counting-sorts
 *     them by segment into items, writing the bucket's segment offsets.
 * With one bucket the partition is skipped (GB_CSR_DIRECT). */
#include "common/layout.h"
#include "common/pack.h"

/* The sort key of item i: its segment id; GB_ID_NONE, and an id out of range, which also sets
 * status GB_KERR_BAD_INDEX, sort last as p.num_segments. */
GB_FN uint gb_csr_key(const __global uint *seg, uint i, gb_csr_params p, __global uint *status)
{
    uint k = seg[i];
    if (k < p.num_segments)
        return k;
    if (k != GB_ID_NONE)
        atomic_cmpxchg(status, GB_KERR_OK, GB_KERR_BAD_INDEX);
    return p.num_segments;
}

/* Reads: seg, chunk t of it (twice: the second time from cache). Writes: words[q] for q in
 * the chunk's range [t * p.chunk, ...): each of its items as (key - bucket's first key) <<
 * p.chunk_bits | (item - first item of the chunk), by bucket and in item order within one; and
 * starts[t * (p.buckets + 1) + b], the offset of bucket b's piece in that range (its entry
 * p.buckets being the chunk's length). */
__kernel void gb_csr_partition(const __global uint *seg, __global uint *starts, __global uint *words,
                               gb_csr_params p, __global uint *status)
{
    uint t = get_global_id(0);
    if (t >= p.tiles)
        return;
    uint pos[GB_CSR_MAX_BUCKETS];
    for (uint b = 0; b < p.buckets; b++)
        pos[b] = 0;
    uint s = t * p.chunk, e = min(s + p.chunk, p.n);
    for (uint i = s; i < e; i++)
        pos[gb_csr_key(seg, i, p, status) >> p.shift]++;
    __global uint *row = starts + (size_t)t * (p.buckets + 1u);
    uint run = s;
    for (uint b = 0; b < p.buckets; b++) {
        uint c = pos[b];
        pos[b] = run;
        row[b] = run - s;
        run += c;
    }
    row[p.buckets] = e - s;
    uint low = (1u << p.shift) - 1u;
    for (uint i = s; i < e; i++) {
        uint k = gb_csr_key(seg, i, p, status);
        words[pos[k >> p.shift]++] = (k & low) << p.chunk_bits | (i - s);
    }
}

/* Reads: starts, and bucket b's pieces of words (with GB_CSR_DIRECT: seg, the one bucket being
 * every item). Writes: items[q] for the bucket's items, by key and then in item order (the
 * chunks in order, each piece in item order), and offsets[k] for the bucket's keys k in
 * [b << shift, min((b + 1) << shift, num_segments + 1)): the first position of key k. offsets
 * holds the key counts meanwhile (each bucket owns its range of it); the bucket's first
 * position is the number of items in the buckets before it. */
__kernel void gb_csr_bucket(const __global uint *starts, const __global uint *words, __global uint *offsets,
                            __global uint *items, gb_csr_params p, __global uint *status)
{
    uint b = get_global_id(0);
    if (b >= p.buckets)
        return;
    uint lo = b << p.shift;
    uint hi = (p.num_segments - lo < (1u << p.shift) ? p.num_segments : lo + (1u << p.shift) - 1u) + 1u;
    for (uint k = lo; k < hi; k++)
        offsets[k] = 0;
    uint base = 0, cb = p.chunk_bits, cmask = p.chunk - 1u;
    __global uint *count = offsets + lo;
    if (p.flags & GB_CSR_DIRECT) {
        for (uint i = 0; i < p.n; i++)
            offsets[gb_csr_key(words, i, p, status)]++;
    } else {
        for (uint t = 0; t < p.tiles; t++) {
            const __global uint *row = starts + (size_t)t * (p.buckets + 1u);
            uint s = t * p.chunk + row[b], e = t * p.chunk + row[b + 1u];
            base += row[b];
            for (uint q = s; q < e; q++)
                count[words[q] >> cb]++;
        }
    }
    uint run = base;
    for (uint k = lo; k < hi; k++) {
        uint c = offsets[k];
        offsets[k] = run;
        run += c;
    }
    /* Each key's counter walks from its start to the next key's start. */
    if (p.flags & GB_CSR_DIRECT) {
        for (uint i = 0; i < p.n; i++)
            items[offsets[gb_csr_key(words, i, p, status)]++] = i;
    } else {
        for (uint t = 0; t < p.tiles; t++) {
            const __global uint *row = starts + (size_t)t * (p.buckets + 1u);
            uint s = t * p.chunk + row[b], e = t * p.chunk + row[b + 1u];
            for (uint q = s; q < e; q++) {
                uint w = words[q];
                items[count[w >> cb]++] = t * p.chunk + (w & cmask);
            }
        }
    }
    for (uint k = hi - 1u; k > lo; k--)
        offsets[k] = offsets[k - 1u];
    offsets[lo] = base;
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
