/* SPDX-License-Identifier: MIT */
/* Voxel and edge hash tables (DESIGN §4): insertion with 64-bit CAS, a compaction over the
 * table's slots into canonical dense ids (the keys in order of fmix64; common/hash.h,
 * gb_hash_cluster_id), and lookup. All kernels bounds-check get_global_id(0) against
 * p.n because the host pads global sizes to a multiple of the local size (PoCL has no
 * non-uniform work-groups). */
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
 * gets GB_KERR_TABLE_FULL: the host must retry with a larger table, nothing is dropped silently.
 * DESIGN §4: open addressing, linear probing, atom_cmpxchg on 64-bit keys. */
__kernel void gb_hash_insert(const __global ulong *keys, __global ulong *table, __global uint *rec_slot,
                             gb_graph_params p, __global uint *status)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    ulong key = keys[i];
    uint slot = GB_ID_NONE;
    /* Once some key found the table full the pass is void (the host retries larger): the rest
     * skip their probes, so that a too-small table costs one sweep, not one per key. */
    if (key != GB_KEY_EMPTY && *(volatile __global uint *)status == GB_KERR_OK) {
        slot = gb_hash_insert_key(table, p.mask, key);
        if (slot == GB_ID_NONE)
            atomic_cmpxchg(status, GB_KERR_OK, GB_KERR_TABLE_FULL);
    }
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

/* Reads: table[0..p.n) (p.n the capacity). Writes: flags[s] = 1 when slot s holds a key, else 0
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

/* Reads: table[0..p.n) (p.n the capacity, p.mask = p.n - 1; at least one slot empty), rank (the
 * exclusive scan of gb_hash_flag's flags), spill[0] (gb_hash_wrap), p.num_segments = the
 * number of distinct keys (the scan's total: the range of the ids, the segments of the CSRs by
 * id). Writes: slot_ids[s] = canonical dense id of the key in slot s (gb_hash_cluster_id: the
 * keys of smaller fmix64), GB_ID_NONE for an empty slot, and dense_keys[id] = that key.
 * DESIGN §4: ids come from a compaction (prefix sum) over the occupied slots; they depend on the
 * set of keys only, never on which thread won a slot. One work-item a slot: the table and ranks
 * stream, a cluster's walk stays in cache, and dense_keys[id] lands within a cluster's length
 * of rank[s] - spill. */
__kernel void gb_hash_assign(const __global ulong *table, const __global uint *rank, const __global uint *spill,
                             __global uint *slot_ids, __global ulong *dense_keys, gb_graph_params p)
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
