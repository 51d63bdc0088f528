/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_HASH_H
#define GB_COMMON_HASH_H

#include "common/compat.h"
#include "common/layout.h"
#include "common/pack.h"

/* Slot hash of the 64-bit keys: the MurmurHash3 finaliser (fmix64), whose avalanche spreads the
 * low, structured bits of packed voxel keys over the whole word. It is a bijection of 64-bit
 * words, so it also orders the keys: the dense ids of DESIGN §4 count the keys of smaller
 * fmix64 (gb_hash_cluster_id). Shared with the host so that tests can build keys that all hash
 * to one slot. GB_HASH_FMIX64_STEPS applies it in place to a variable of a 64-bit type, also a
 * vector one. */
#define GB_HASH_FMIX64_STEPS(k) \
    ((k) ^= (k) >> 33, (k) *= 0xff51afd7ed558ccdUL, (k) ^= (k) >> 33, (k) *= 0xc4ceb9fe1a85ec53UL, (k) ^= (k) >> 33)

GB_FN gb_u64 gb_hash_fmix64(gb_u64 k)
{
    GB_HASH_FMIX64_STEPS(k);
    return k;
}

/* Home slot of key in a table of mask+1 slots (a power of two up to 2^31): the top bits of its
 * fmix64, so that home slots rise with fmix64 (the order of the ids) at every capacity. The
 * multiply is the shift by 32 - log2(mask + 1) without a shift by 32 at one slot. */
GB_FN gb_u32 gb_hash_slot_of(gb_u64 fmix, gb_u32 mask)
{
    return (gb_u32)(((fmix >> 32) * ((gb_u64)mask + 1u)) >> 32);
}

GB_FN gb_u32 gb_hash_slot(gb_u64 key, gb_u32 mask) { return gb_hash_slot_of(gb_hash_fmix64(key), mask); }

/* The canonical dense ids of DESIGN §4's compaction over the slots of a linear-probing table
 * (mask+1 slots, never emptied, at least one empty): the id of a key is the number of keys of
 * the table whose fmix64 is smaller. That depends on the set of keys only, not on the order of
 * insertion (which atomics decide), nor on the capacity or the records' order. Computed from
 * the slots: the set of occupied slots does not depend on the order of insertion, so neither
 * does the set of keys of each cluster (maximal cyclic run of occupied slots; a key lies in the
 * cluster of its home slot); only their arrangement inside the cluster does. Home slots rise
 * with fmix64, so a cluster that does not wrap past the last slot, starting at slot a, holds
 * the keys ranked rank(a) - spill up to its length further, where rank(a) counts the occupied
 * slots before a (the exclusive scan of the occupancy flags) and spill is the number of keys of
 * the wrapping cluster (the one holding both the last slot and slot 0, if any) that are homed
 * in its top part (from its first slot to the last slot of the table) but lie in slot 0 on
 * (gb_hash_wrap_spill). Within a cluster, a key's place is the count of its keys of smaller
 * fmix64. The wrapping cluster holds the smallest keys (homed from slot 0 on: ids from 0) and
 * the largest (homed in its top part: ids ending at count - 1). */

/* spill of the table (see above): 0 unless both the last slot and slot 0 hold keys. Serial,
 * O(length of that cluster); both walks stop after mask steps at most. */
GB_FN gb_u32 gb_hash_wrap_spill(const GB_GLOBAL gb_u64 *table, gb_u32 mask)
{
    if (table[mask] == GB_KEY_EMPTY || table[0] == GB_KEY_EMPTY)
        return 0;
    gb_u32 first = mask, probe = 0;
    while (probe++ < mask && table[(first - 1u) & mask] != GB_KEY_EMPTY)
        first = (first - 1u) & mask;
    /* Keys homed in [first, mask], against the slots there. */
    gb_u32 top = 0, s = first;
    for (probe = 0; probe <= mask && table[s] != GB_KEY_EMPTY; probe++, s = (s + 1u) & mask)
        top += gb_hash_slot(table[s], mask) >= first ? 1u : 0u;
    return top - (mask - first + 1u);
}

/* Dense id of the key in table[slot] (occupied): rank is the number of occupied slots before
 * slot, count the occupied slots in all (the distinct keys), spill as gb_hash_wrap_spill().
 * O(cluster length): the clusters are short at the loads used (≤ 0.5) and lie in a few cache
 * lines; keys that all share one home slot make it quadratic, like their insertion. Both walks
 * stop at an empty slot, and after mask steps at most, so they end even when the precondition
 * is broken (the table full; the callers report that before calling). */
GB_FN gb_u32 gb_hash_cluster_id(const GB_GLOBAL gb_u64 *table, gb_u32 mask, gb_u32 slot, gb_u32 rank, gb_u32 count,
                                gb_u32 spill)
{
    gb_u64 h = gb_hash_fmix64(table[slot]);
    gb_u32 before = 0, after = 0, smaller = 0;
    gb_u32 s = (slot - 1u) & mask;
    for (; before < mask; before++, s = (s - 1u) & mask) {
        gb_u64 k = table[s];
        if (k == GB_KEY_EMPTY)
            break;
        smaller += gb_hash_fmix64(k) < h ? 1u : 0u;
    }
    s = (slot + 1u) & mask;
    for (; after < mask; after++, s = (s + 1u) & mask) {
        gb_u64 k = table[s];
        if (k == GB_KEY_EMPTY)
            break;
        smaller += gb_hash_fmix64(k) < h ? 1u : 0u;
    }
    gb_u32 first = (slot - before) & mask, len = before + after + 1u;
    /* The wrapping cluster: its keys homed from slot 0 on come first of all, those homed in
     * its top part last. */
    if (first + (gb_u64)len > (gb_u64)mask + 1u)
        return gb_hash_slot(table[slot], mask) >= first ? count - len + smaller : smaller;
    /* rank - before is the first slot's rank, which counts the wrapping cluster's slots from
     * slot 0 on; spill of its keys there rank last instead. */
    return rank - before - spill + smaller;
}

/* The compaction streams over the table in chunks of GB_HASH_CHUNK slots (8 KiB of keys), one
 * work-item a chunk: gb_hash_chunk_count counts the chunk's occupied slots, their exclusive scan
 * gives each chunk's rank, and gb_hash_chunk_assign numbers the keys of every cluster that
 * starts in the chunk (its first slot there), reading the cluster once, past the chunk's end if
 * it runs on. The ids are gb_hash_cluster_id's. Clusters of up to GB_HASH_RUN keys are ranked
 * from a private copy of their fmix64s; longer ones (adversarial keys) hash again per pair. */
#define GB_HASH_CHUNK 1024u
#define GB_HASH_RUN 32u

/* Chunks of a table of cap slots. */
GB_FN gb_u32 gb_hash_chunks(gb_u32 cap) { return (gb_u32)(((gb_u64)cap + GB_HASH_CHUNK - 1u) / GB_HASH_CHUNK); }

/* Occupied slots of chunk t of a table of mask+1 slots. */
GB_FN gb_u32 gb_hash_chunk_count(const GB_GLOBAL gb_u64 *table, gb_u32 mask, gb_u32 t)
{
    gb_u64 s = (gb_u64)t * GB_HASH_CHUNK, e = s + GB_HASH_CHUNK;
    e = e < (gb_u64)mask + 1u ? e : (gb_u64)mask + 1u;
    gb_u32 c = 0;
    for (gb_u64 i = s; i < e; i++)
        c += table[i] != GB_KEY_EMPTY ? 1u : 0u;
    return c;
}

/* Ranks and writes the cluster whose first slot is a (the slot before it empty): slot_ids and
 * dense_keys of each of its keys, base being the rank of slot a minus spill (its first id unless
 * it wraps past the last slot); count as in gb_hash_cluster_id. Returns its length. The walk
 * stops after mask + 1 slots. */
GB_FN gb_u32 gb_hash_cluster_assign(const GB_GLOBAL gb_u64 *table, gb_u32 mask, gb_u32 a, gb_u32 base, gb_u32 count,
                                    GB_GLOBAL gb_u32 *slot_ids, GB_GLOBAL gb_u64 *dense_keys)
{
    gb_u64 cap = (gb_u64)mask + 1u;
    gb_u64 h[GB_HASH_RUN];
    gb_u32 len = 0;
    while (len < cap && table[(a + len) & mask] != GB_KEY_EMPTY) {
        if (len < GB_HASH_RUN)
            h[len] = gb_hash_fmix64(table[(a + len) & mask]);
        len++;
    }
    int wraps = (gb_u64)a + len > cap;
    for (gb_u32 j = 0; j < len; j++) {
        gb_u32 sj = (a + j) & mask, smaller = 0;
        gb_u64 key = table[sj];
        gb_u64 hj = len <= GB_HASH_RUN ? h[j] : gb_hash_fmix64(key);
        if (len <= GB_HASH_RUN)
            for (gb_u32 i = 0; i < len; i++)
                smaller += h[i] < hj ? 1u : 0u;
        else
            for (gb_u32 i = 0; i < len; i++)
                smaller += gb_hash_fmix64(table[(a + i) & mask]) < hj ? 1u : 0u;
        /* The wrapping cluster: its keys homed from slot 0 on come first of all, those homed
         * in its top part last. */
        gb_u32 id = !wraps ? base + smaller : gb_hash_slot_of(hj, mask) >= a ? count - len + smaller : smaller;
        slot_ids[sj] = id;
        dense_keys[id] = key;
    }
    return len;
}

/* Writes slot_ids[s] for the slots of chunk t: the id of its key (for the clusters starting in
 * the chunk, every slot of theirs, also past the chunk), GB_ID_NONE for an empty slot; and
 * dense_keys[id] = key. rank: the occupied slots before the chunk; count and spill as in
 * gb_hash_cluster_id. A chunk's leading slots that continue a cluster from before it (or, in
 * chunk 0, the wrapping cluster) are that cluster's starter's. The host's reference of the
 * device's gb_hash_assign. */
GB_FN void gb_hash_chunk_assign(const GB_GLOBAL gb_u64 *table, gb_u32 mask, gb_u32 t, gb_u32 rank, gb_u32 count,
                                gb_u32 spill, GB_GLOBAL gb_u32 *slot_ids, GB_GLOBAL gb_u64 *dense_keys)
{
    gb_u64 cap = (gb_u64)mask + 1u, s = (gb_u64)t * GB_HASH_CHUNK, e = s + GB_HASH_CHUNK;
    e = e < cap ? e : cap;
    if (table[(gb_u32)(s + mask) & mask] != GB_KEY_EMPTY)
        for (; s < e && table[s] != GB_KEY_EMPTY; s++)
            rank++;
    while (s < e) {
        if (table[s] == GB_KEY_EMPTY) {
            slot_ids[s] = GB_ID_NONE;
            s++;
            continue;
        }
        gb_u32 len = gb_hash_cluster_assign(table, mask, (gb_u32)s, rank - spill, count, slot_ids, dense_keys);
        rank += len;
        s += len;
    }
}

#if GB_DEVICE
/* Inserts key into an open-addressing table of mask+1 slots (linear probing, 64-bit CAS).
 * Returns the slot now holding key, or GB_ID_NONE when every slot was probed without finding key
 * or an empty slot (the table is full), or when status shows that another key found it full:
 * the caller raises the overflow flag. A key never occupies two slots: a thread only moves on
 * past a slot holding another key, and slots never empty. Every probe is the CAS itself, which
 * returns what the slot held: a plain read first (to skip the atomic where the key is there
 * already) would race with other work-items' CAS on that slot, and a device that reads 64 bits
 * as two halves could see half a key there, move on and insert the key twice. The loop is
 * bounded by the capacity, so a full table cannot hang; every 64 probes it reads status (with
 * an atomic, for the same reason), so that once the table is full, which voids the pass (the
 * host retries larger), each key stops within 64 probes: a too-small table costs about one
 * pass, not one per key. */
GB_FN gb_u32 gb_hash_insert_key(__global gb_u64 *table, gb_u32 mask, gb_u64 key, __global gb_u32 *status)
{
    gb_u32 slot = gb_hash_slot(key, mask);
    for (gb_u32 probe = 0; probe <= mask; probe++) {
        gb_u64 cur = atom_cmpxchg((volatile __global gb_u64 *)&table[slot], GB_KEY_EMPTY, key);
        if (cur == GB_KEY_EMPTY || cur == key)
            return slot;
        slot = (slot + 1u) & mask;
        if ((probe & 63u) == 63u && atomic_or(status, 0u) != GB_KERR_OK)
            return GB_ID_NONE;
    }
    return GB_ID_NONE;
}

/* Finds key's slot (after all inserts finished), or GB_ID_NONE when key is absent. */
GB_FN gb_u32 gb_hash_find_key(const __global gb_u64 *table, gb_u32 mask, gb_u64 key)
{
    gb_u32 slot = gb_hash_slot(key, mask);
    for (gb_u32 probe = 0; probe <= mask; probe++) {
        gb_u64 cur = table[slot];
        if (cur == key)
            return slot;
        if (cur == GB_KEY_EMPTY)
            return GB_ID_NONE;
        slot = (slot + 1u) & mask;
    }
    return GB_ID_NONE;
}
#endif

#endif
