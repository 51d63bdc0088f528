/* SPDX-License-Identifier: MIT */
/* Voxel and edge hash tables (DESIGN §4): insertion with 64-bit CAS, compaction into dense ids
 * numbered by first occurrence, and lookup. All kernels bounds-check get_global_id(0) against
 * p.n because the host pads global sizes to a multiple of the local size (PoCL has no
 * non-uniform work-groups). */
#include "common/hash.h"
#include "common/layout.h"
#include "common/pack.h"

/* Reads: nothing. Writes: table[0..p.n) = GB_KEY_EMPTY, first[0..p.n) = GB_ID_NONE.
 * Invariant: p.n is the capacity. */
__kernel void gb_hash_clear(__global ulong *table, __global uint *first, gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    table[i] = GB_KEY_EMPTY;
    first[i] = GB_ID_NONE;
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

/* Reads: rec_slot[0..p.n). Writes: first[slot] = smallest record index that holds the slot's key.
 * atomic_min is order-independent, so the result is the same whatever thread runs first. */
__kernel void gb_hash_first(const __global uint *rec_slot, __global uint *first, gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    uint slot = rec_slot[i];
    /* first[slot] only decreases, so a plain read that is already <= i is final enough to skip
     * the atomic: later records of a key then cost a load, not a serialising read-modify-write. */
    if (slot != GB_ID_NONE && ((volatile __global uint *)first)[slot] > i)
        atomic_min(&first[slot], i);
}

/* Reads: rec_slot, first. Writes: flags[i] = 1 when record i is its key's first occurrence. */
__kernel void gb_hash_flag(const __global uint *rec_slot, const __global uint *first, __global uint *flags,
                           gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    uint slot = rec_slot[i];
    flags[i] = (slot != GB_ID_NONE && first[slot] == i) ? 1u : 0u;
}

/* Reads: keys, rec_slot, first, rank (exclusive scan of the flags). Writes: ids[i] = dense id of
 * keys[i] (GB_ID_NONE without a key), dense_keys[id] = key, slot_ids[slot] = id. Ids count keys
 * in order of first occurrence, so they do not depend on which thread won a slot. */
__kernel void gb_hash_assign(const __global ulong *keys, const __global uint *rec_slot, const __global uint *first,
                             const __global uint *rank, __global uint *ids, __global ulong *dense_keys,
                             __global uint *slot_ids, gb_graph_params p)
{
    uint i = get_global_id(0);
    if (i >= p.n)
        return;
    uint slot = rec_slot[i];
    if (slot == GB_ID_NONE) {
        ids[i] = GB_ID_NONE;
        return;
    }
    uint f = first[slot];
    uint id = rank[f];
    ids[i] = id;
    if (f == i) {
        dense_keys[id] = keys[i];
        slot_ids[slot] = id;
    }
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
