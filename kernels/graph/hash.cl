/* SPDX-License-Identifier: MIT */
/* Voxel and edge hash tables (DESIGN §4): insertion with 64-bit CAS, a compaction over the
 * table's slots into canonical dense ids (the keys in order of fmix64; common/hash.h,
 * gb_hash_cluster_id) in chunks of GB_HASH_CHUNK slots, and lookup. All kernels bounds-check
 * get_global_id(0) against their item count (p.n, or the chunks of p.n slots) because the host
 * pads global sizes to a multiple of the local size (PoCL has no non-uniform work-groups). */
#include "common/hash.h"
#include "common/layout.h"
#include "common/pack.h"

/* Reads: nothing. Writes: table[0..p.n) = GB_KEY_EMPTY. Invariant: p.n is the capacity. The
 * compaction's flags and slot ids are written in full by each compaction, so they need no
 * clearing. */
__kernel void gb_hash_clear(__global ulong *table, gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    table[i] = GB_KEY_EMPTY;
}

/* Reads: keys[0..p.n). Writes: table (capacity p.mask+1), rec_slot[i] = slot of keys[i], or
 * GB_ID_NONE for GB_KEY_EMPTY ("no key") and for a key that found no room, in which case status
 * gets GB_KERR_TABLE_FULL: the host must retry with a larger table, nothing is dropped silently
 * (once the table is full, the rest of the pass gives up early: gb_hash_insert_key). DESIGN §4:
 * open addressing, linear probing, atom_cmpxchg on 64-bit keys. */
__kernel void gb_hash_insert(const __global ulong *keys, __global ulong *table, __global uint *rec_slot,
                             gb_graph_params p, __global uint *status)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    ulong key = keys[i];
    uint slot = key == GB_KEY_EMPTY ? GB_ID_NONE : gb_hash_insert_key(table, p.mask, key, status);
    if (key != GB_KEY_EMPTY && slot == GB_ID_NONE)
        atomic_cmpxchg(status, GB_KERR_OK, GB_KERR_TABLE_FULL);
    rec_slot[i] = slot;
}

/* Reads: src[0..p.n), dst[0..p.n) (dense voxel ids). Writes: keys[i] = src << 32 | dst, or
 * GB_KEY_EMPTY when either id is GB_ID_NONE (the record has no edge). DESIGN §4: edge keys go
 * through the same hash routine as voxel keys. */
__kernel void gb_edge_keys(const __global uint *src, const __global uint *dst, __global ulong *keys,
                           gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    uint s = src[i], d = dst[i];
    keys[i] = (s == GB_ID_NONE || d == GB_ID_NONE) ? GB_KEY_EMPTY : gb_edge_key_pack(s, d);
}

/* No vector wider than 128 bits crosses a call in this file, a built-in one included: such a
 * vector changes the calling convention with the target's vector ISA (a ulong8 return without
 * AVX-512, a ulong4 one without AVX), which clang reports as an error. Wider work is written as
 * loops over lanes, which the compilers vectorize for their own target. */

/* Occupancy bits of the 64 slots from table + w (bit j: slot w + j holds a key). */
ulong gb_hash_occupancy64(const __global ulong *table, uint w)
{
    ulong m = 0;
    for (uint j = 0; j < 64u; j++)
        m |= (table[w + j] != GB_KEY_EMPTY ? 1UL : 0UL) << j;
    return m;
}

/* Reads: table (p.n = capacity, p.mask = p.n - 1). Writes: counts[t] = the occupied slots of
 * chunk t (GB_HASH_CHUNK slots; gb_hash_chunk_count), for t < gb_hash_chunks(p.n): the input of
 * the exclusive scan that ranks the chunks; and, when the chunks are full (p.n >=
 * GB_HASH_CHUNK), occ[w] = the occupancy bits of slots 64w .. 64w + 63 (gb_hash_occupancy64),
 * which gb_hash_assign reads instead of the keys. One work-item a chunk; streams 8 B a slot in
 * and 1 bit out. */
__kernel void gb_hash_count(const __global ulong *table, __global uint *counts, __global ulong *occ,
                            gb_graph_params p)
{
    uint t = get_global_id(0);
    if (t >= gb_hash_chunks(p.n))
        return;
    if (p.n < GB_HASH_CHUNK) {
        counts[t] = gb_hash_chunk_count(table, p.mask, t);
        return;
    }
    uint c = 0, w0 = t * (GB_HASH_CHUNK / 64u);
    for (uint w = 0; w < GB_HASH_CHUNK / 64u; w++) {
        ulong m = gb_hash_occupancy64(table, 64u * (w0 + w));
        occ[w0 + w] = m;
        c += (uint)popcount(m);
    }
    counts[t] = c;
}

/* The compaction for GPUs (gb_cl_graph_set_compaction), one work-item a slot, in place of the
 * chunks' serial loops that a GPU would run on too few threads with uncoalesced loads: flags,
 * then a scan of all the slots' flags, then gb_hash_assign_slots. The same ids.
 * Reads: table[0..p.n) (p.n the capacity). Writes: flags[s] = 1 when slot s holds a key, else 0
 * (the input of the exclusive scan that ranks the occupied slots). Streams 8 B in, 4 B out a slot. */
__kernel void gb_hash_flag(const __global ulong *table, __global uint *flags, gb_graph_params p)
{
    uint s = get_global_id(0);
    if (s >= p.n)
        return;
    flags[s] = table[s] != GB_KEY_EMPTY ? 1u : 0u;
}

/* Reads: table (capacity p.mask + 1). Writes: spill[0] = gb_hash_wrap_spill(), the correction
 * of the ranks for the cluster that wraps past the last slot. One work-item: a serial walk of
 * that one cluster. */
__kernel void gb_hash_wrap(const __global ulong *table, __global uint *spill, gb_graph_params p)
{
    if (get_global_id(0) == 0)
        spill[0] = gb_hash_wrap_spill(table, p.mask);
}

/* Ranks the cluster of len keys at slot a (2 <= len <= lanes <= 8) in `lanes` lanes, the
 * lanes past its end ranked after it (their fmix64 taken as ~0), and writes its slot ids and
 * dense keys: slot a + j gets id base + rank_j for j < len, GB_ID_NONE past the end, and the
 * lanes past the end write their slot's key to the id base + j, which belongs to a later
 * cluster of the same work-item (gb_hash_assign). */
GB_FN_INLINE void gb_hash_rank_lanes(const __global ulong *table, uint a, uint len, uint lanes, uint base,
                                     __global uint *slot_ids, __global ulong *dense_keys)
{
    ulong key[8], h[8];
    for (uint j = 0; j < lanes; j++) {
        ulong k = table[a + j], f = k;
        GB_HASH_FMIX64_STEPS(f);
        key[j] = k;
        h[j] = j < len ? f : ~(ulong)0;
    }
    for (uint j = 0; j < lanes; j++) {
        uint r = 0;
        for (uint k = 0; k < lanes; k++)
            r += h[k] < h[j] ? 1u : 0u;
        uint id = base + (j < len ? r : j);
        slot_ids[a + j] = j < len ? id : GB_ID_NONE;
        dense_keys[id] = key[j];
    }
}

/* Writes GB_ID_NONE to the slot ids of the 64 slots from w that are from first on: the empty
 * ones keep it, the occupied ones get their ids afterwards. */
void gb_hash_clear_ids(__global uint *slot_ids, uint w, uint first)
{
    if (first <= w) {
        for (uint c = 0; c < 16u; c++)
            vstore4((uint4)(GB_ID_NONE), 0, slot_ids + w + 4u * c);
    } else {
        for (uint j = first - w; j < 64u; j++)
            slot_ids[w + j] = GB_ID_NONE;
    }
}

/* Trailing zeros of x, 64 for 0 (OpenCL C 1.2 has no ctz). */
GB_FN uint gb_ctz64(ulong x) { return (uint)popcount((x & (0UL - x)) - 1UL); }

/* Reads: table (p.n = capacity, p.mask = p.n - 1; at least one slot empty), occ_words (its
 * occupancy bits, gb_hash_count), rank[t] (the exclusive scan of gb_hash_count's counts),
 * spill[0] (gb_hash_wrap), p.num_segments = the number of distinct keys (the scan's total: the
 * range of the ids, the segments of the CSRs by id). Writes: slot_ids[s] = canonical dense id of
 * the key in slot s (gb_hash_cluster_id: the keys of smaller fmix64), GB_ID_NONE for an empty
 * slot, and dense_keys[id] = that key. DESIGN §4: ids come from a compaction (prefix sum) over
 * the occupied slots; they depend on the set of keys only, never on which thread won a slot.
 * One work-item a chunk, computing what gb_hash_chunk_assign (the host's reference) computes,
 * without a branch per slot or per cluster: the chunk goes by 64-slot words of occupancy bits,
 * whose cluster starts (a key with an empty slot before it) are found by bit arithmetic; a key
 * alone in its cluster gets its rank; a cluster of 2-4 or 5-8 keys that lies inside the chunk
 * is ranked in 4 or 8 lanes (gb_hash_rank_lanes: its slots from its first, the lanes past its
 * end ranked after it), without a branch per lane. The lanes past the end write
 * GB_ID_NONE to slots that are empty or that a later cluster of the same work-item overwrites
 * (the keys alone in their cluster come last in each word), and keys to ids of those later
 * clusters; the chunk's slot ids are all GB_ID_NONE before. Longer clusters, those that reach the
 * chunk's last 8 slots or its last 8 ids, and the last chunk (the wrapping cluster) take
 * gb_hash_cluster_assign, the reference's own routine. */
__kernel void gb_hash_assign(const __global ulong *table, const __global ulong *occ_words, const __global uint *rank,
                             const __global uint *spill, __global uint *slot_ids, __global ulong *dense_keys,
                             gb_graph_params p)
{
    uint t = get_global_id(0), chunks = gb_hash_chunks(p.n);
    if (t >= chunks)
        return;
    uint r0 = rank[t], sp = spill[0], mask = p.mask;
    if (t + 1u == chunks) {
        gb_hash_chunk_assign(table, mask, t, r0, p.num_segments, sp, slot_ids, dense_keys);
        return;
    }
    /* Not the last chunk: the table has at least two full chunks, a multiple of 64 slots. */
    uint s0 = t * GB_HASH_CHUNK, e0 = s0 + GB_HASH_CHUNK;
    /* Slots before the first cluster start continue a cluster of an earlier chunk: not ours. */
    uint prev = table[(s0 - 1u) & mask] != GB_KEY_EMPTY ? 1u : 0u, lead = 0;
    if (prev)
        while (lead < GB_HASH_CHUNK && table[s0 + lead] != GB_KEY_EMPTY)
            lead++;
    if (lead == GB_HASH_CHUNK)
        return;
    /* The ids this chunk owns end at the rank of its last owned slot + 1: the next chunk's
     * rank, plus the run of keys past e0 that continues its last cluster. */
    uint ext = 0;
    if (table[e0 - 1u] != GB_KEY_EMPTY)
        while (ext < mask && table[(e0 + ext) & mask] != GB_KEY_EMPTY)
            ext++;
    uint id_end = rank[t + 1u] + ext - sp;
    ulong occ = occ_words[s0 / 64u];
    uint before = r0; /* occupied slots before the current word */
    /* The chunk's own slots get GB_ID_NONE first (4 KiB, in cache when the clusters that
     * follow write their keys' ids there). */
    for (uint w = s0; w < e0; w += 64u)
        gb_hash_clear_ids(slot_ids, w, s0 + lead);
    for (uint w = s0; w < e0; w += 64u) {
        ulong next = occ_words[(w + 64u) / 64u];
        ulong starts = occ & ~((occ << 1) | (ulong)prev);
        /* occ >> 1 with next's slot 0 as bit 63, written as a rotate of occ with that bit in
         * its bit 0: clang turns (occ >> 1) | (next << 63) into a funnel shift (llvm.fshl),
         * which Oclgrind cannot run, and rotate() into a rotate instruction on a CPU. */
        ulong single = starts & ~rotate((occ & ~1UL) | (next & 1UL), 63UL);
        starts &= ~single;
        while (starts != 0) {
            uint b = gb_ctz64(starts);
            starts &= starts - 1UL;
            uint a = w + b;
            uint len = gb_ctz64(~(occ >> b));
            if (b + len == 64u)
                len += gb_ctz64(~next);
            uint base = before + popcount(occ & ((1UL << b) - 1UL)) - sp;
            if (len <= 4u && a + 4u <= e0 && base + 4u <= id_end)
                gb_hash_rank_lanes(table, a, len, 4u, base, slot_ids, dense_keys);
            else if (len <= 8u && a + 8u <= e0 && base + 8u <= id_end)
                gb_hash_rank_lanes(table, a, len, 8u, base, slot_ids, dense_keys);
            else
                (void)gb_hash_cluster_assign(table, mask, a, base, p.num_segments, slot_ids, dense_keys);
        }
        /* Keys alone in their cluster (47% of the clusters at load 0.5): their id is the rank.
         * After the longer clusters, whose lanes past their end may have written there. */
        while (single != 0) {
            uint b = gb_ctz64(single);
            single &= single - 1UL;
            uint id = before + popcount(occ & ((1UL << b) - 1UL)) - sp;
            slot_ids[w + b] = id;
            dense_keys[id] = table[w + b];
        }
        before += popcount(occ);
        prev = (uint)(occ >> 63);
        occ = next;
    }
}

/* Reads: table[0..p.n) (p.n the capacity, p.mask = p.n - 1; at least one slot empty), rank (the
 * exclusive scan of gb_hash_flag's flags), spill[0] (gb_hash_wrap), p.num_segments = the
 * number of distinct keys. Writes what gb_hash_assign writes, one work-item a slot: its key's id
 * from a walk of its cluster (gb_hash_cluster_id), which hashes each of the cluster's keys. */
__kernel void gb_hash_assign_slots(const __global ulong *table, const __global uint *rank,
                                   const __global uint *spill, __global uint *slot_ids, __global ulong *dense_keys,
                                   gb_graph_params p)
{
    uint s = get_global_id(0);
    if (s >= p.n)
        return;
    ulong key = table[s];
    if (key == GB_KEY_EMPTY) {
        slot_ids[s] = GB_ID_NONE;
        return;
    }
    uint id = gb_hash_cluster_id(table, p.mask, s, rank[s], p.num_segments, spill[0]);
    slot_ids[s] = id;
    dense_keys[id] = key;
}

/* Reads: rec_slot[0..p.n) (gb_hash_insert's slots), slot_ids (after gb_hash_assign). Writes:
 * ids[i] = slot_ids[rec_slot[i]], GB_ID_NONE for a record without a key: the records' dense
 * ids, a lookup by slot (one gather a record). */
__kernel void gb_hash_ids(const __global uint *rec_slot, const __global uint *slot_ids, __global uint *ids,
                          gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    uint slot = rec_slot[i];
    ids[i] = slot == GB_ID_NONE ? GB_ID_NONE : slot_ids[slot];
}

/* Reads: keys[0..p.n), table, slot_ids (after gb_hash_assign). Writes: ids[i] = dense id of
 * keys[i], GB_ID_NONE when the key is absent or GB_KEY_EMPTY. */
__kernel void gb_hash_lookup(const __global ulong *keys, const __global ulong *table, const __global uint *slot_ids,
                             __global uint *ids, gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    ulong key = keys[i];
    uint slot = key == GB_KEY_EMPTY ? GB_ID_NONE : gb_hash_find_key(table, p.mask, key);
    ids[i] = slot == GB_ID_NONE ? GB_ID_NONE : slot_ids[slot];
}
