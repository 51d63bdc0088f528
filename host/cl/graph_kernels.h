/* SPDX-License-Identifier: MIT */
#ifndef GB_CL_GRAPH_KERNELS_H
#define GB_CL_GRAPH_KERNELS_H

#include <stdint.h>

#include "cl/device.h"

/* Host wrappers of the graph kernels (the .cl files of kernels/graph, DESIGN §4-§5). Every function enqueues
 * on ctx->queue (in order) and returns when its work is enqueued, except where it must read a
 * result back (counts, totals, the overflow status), which it says. Buffers are the caller's
 * (gb_cl_buffer_create); sizes are in elements. Device errors come back as GB_DEVICE_OOM when an
 * allocation failed (halve the round and retry, DESIGN §7) and GB_OPENCL otherwise, logged.
 * Global sizes are padded to a multiple of the local size and every kernel bounds-checks. */
typedef struct gb_cl_graph gb_cl_graph;

/* Builds the graph program (graph/graph.cl, which includes hash.cl, scan.cl, csr.cl,
 * segmented_sum.cl and transfer.cl; options may be NULL) and creates its kernels. local_size is the work-group size of
 * every launch: a power of two from 1 to 256, 0 meaning 64. Results do not depend on it. On
 * success *out is owned by the caller (gb_cl_graph_destroy); on failure it is NULL. */
gb_status gb_cl_graph_create(gb_cl_context *ctx, size_t local_size, const char *options, gb_cl_graph **out);
void gb_cl_graph_destroy(gb_cl_graph *g);

/* As gb_cl_graph_create(), with the kernels taken from program, built by the caller from a
 * source that includes graph/graph.cl (kernels/gbgi/gbgi.cl does): one program build instead
 * of two, which on PoCL saves its per-build preprocessing (~35 ms a render). The graph keeps
 * its own reference to program. */
gb_status gb_cl_graph_create_in(gb_cl_context *ctx, size_t local_size, cl_program program, gb_cl_graph **out);

/* Gives back the temporaries that the graph keeps between calls (the hash's slot list, the CSR
 * build's buffers), e.g. before a retry with less memory (DESIGN §7). */
void gb_cl_graph_release_scratch(gb_cl_graph *g);

/* Which hash compaction gb_cl_hash_compact runs (the same ids either way): in chunks of
 * GB_HASH_CHUNK slots, one serial work-item a chunk (CPUs: few threads, long vectors), or one
 * work-item a slot (GPUs: many threads, coalesced loads). AUTO (what gb_cl_graph_create sets):
 * the variable GBGI_HASH_COMPACT=chunks|slots if set, else slots on a GPU or accelerator and
 * chunks otherwise. Set it before gb_cl_hash_init: the table's rank buffer is sized for it. */
enum { GB_CL_COMPACT_AUTO, GB_CL_COMPACT_CHUNKS, GB_CL_COMPACT_SLOTS };
void gb_cl_graph_set_compaction(gb_cl_graph *g, int mode);
/* The compaction set: GB_CL_COMPACT_CHUNKS or GB_CL_COMPACT_SLOTS. */
int gb_cl_graph_compaction(const gb_cl_graph *g);

/* Seconds spent in gb_cl_graph_create's build, and how many of its programs (one) came from
 * the program cache. */
double gb_cl_graph_build_seconds(const gb_cl_graph *g);
int gb_cl_graph_cached_programs(const gb_cl_graph *g);

/* An open-addressing table of 64-bit keys on the device (DESIGN §4): table[capacity] keys,
 * rank[gb_hash_chunks(capacity)] (the compaction's counts of occupied slots per chunk, then
 * their exclusive scan; rank[capacity], flags then their scan, for the compaction per slot),
 * occ[capacity / 64] (the occupancy bits, 64 slots a word), slot_ids[capacity] (dense id of each
 * slot, GB_ID_NONE for an empty one, after gb_cl_hash_compact). The
 * caller owns the struct, zeroed before first use; gb_cl_hash_init() allocates the buffers (or
 * keeps those of an earlier use when they are large enough: a table reused round after round
 * costs no new pages) and clears the table, gb_cl_hash_cleanup() releases them. */
typedef struct gb_cl_hash {
    cl_mem table, rank, occ, slot_ids;
    uint32_t capacity;  /* power of two */
    uint32_t allocated; /* slots the buffers hold (>= capacity) */
    int rank_slots;     /* rank holds a word per slot (the compaction per slot), not per chunk */
} gb_cl_hash;

/* capacity must be a power of two from 1 to 2^31 (GB_USAGE otherwise). */
gb_status gb_cl_hash_init(gb_cl_graph *g, uint32_t capacity, gb_cl_hash *h);
void gb_cl_hash_cleanup(gb_cl_graph *g, gb_cl_hash *h);

/* Empties the table (every slot GB_KEY_EMPTY), ready for the next insert; rank and slot_ids are
 * rewritten by each compaction. */
gb_status gb_cl_hash_clear(gb_cl_graph *g, gb_cl_hash *h);

/* Inserts keys[0..n) (keys equal to GB_KEY_EMPTY mean "no key" and are skipped) and writes
 * rec_slot[i], the slot of keys[i] (n uint). Blocks to read the overflow status: GB_TABLE_FULL
 * (logged at debug level only, since the caller is expected to retry with a larger table) when
 * some key found no room. A table is full when no slot is empty: an insert whose keys fill the
 * last empty slot exactly returns GB_OK, and gb_cl_hash_compact() reports it full. */
gb_status gb_cl_hash_insert(gb_cl_graph *g, gb_cl_hash *h, cl_mem keys, uint32_t n, cl_mem rec_slot);

/* After one gb_cl_hash_insert() with rec_slot since the table was cleared
 * (gb_cl_hash_init or gb_cl_hash_clear; insert all keys of a round in one call): gives every
 * distinct key a canonical dense id, writes ids[i] (n uint; GB_ID_NONE for "no key"),
 * dense_keys[id] (room for n ulong) and the table's slot ids, and reads back *count, the number
 * of distinct keys. The id of a key is the number of distinct keys whose gb_hash_fmix64 is
 * smaller (fmix64 is a bijection, so dense_keys is sorted by it): it depends on the set of keys
 * only, never on the order of keys[], on which thread won an atomic, on the work-group size or
 * on the table's capacity. The ids are not in order of first occurrence. The dense keys come
 * from the table. ids may be NULL: then only the dense keys, the slot ids and
 * *count are written, and gb_cl_hash_ids() gives the records' ids later. GB_TABLE_FULL (logged
 * at debug level) when no slot is empty, with *count 0 and no ids, dense keys or slot ids
 * written: retry with a larger table. Streams over the capacity (DESIGN §4's compaction over
 * occupied slots) in chunks of GB_HASH_CHUNK slots: a pass that counts each chunk's occupied
 * slots, a work-efficient scan of the counts (gb_cl_scan), an assign pass that ranks the keys
 * of each cluster of occupied slots starting in the chunk (gb_hash_chunk_assign in
 * common/hash.h), then one gather per record for ids; or per slot (gb_cl_graph_set_compaction). */
gb_status gb_cl_hash_compact(gb_cl_graph *g, gb_cl_hash *h, cl_mem rec_slot, uint32_t n, cl_mem ids,
                             cl_mem dense_keys, uint32_t *count);

/* After gb_cl_hash_compact(): ids[i] = dense id of the key in slot rec_slot[i] (n uint, the
 * insert's rec_slot), GB_ID_NONE where rec_slot[i] is GB_ID_NONE. What gb_cl_hash_compact()
 * writes to its ids. */
gb_status gb_cl_hash_ids(gb_cl_graph *g, gb_cl_hash *h, cl_mem rec_slot, uint32_t n, cl_mem ids);

/* After gb_cl_hash_compact(): ids[i] = dense id of keys[i], GB_ID_NONE when absent. */
gb_status gb_cl_hash_lookup(gb_cl_graph *g, gb_cl_hash *h, cl_mem keys, uint32_t n, cl_mem ids);

/* The whole voxel/edge pipeline: initialises *h (zeroed, or holding a table of an earlier call
 * to reuse) with capacity (0: the smallest power of two ≥ 2n, the load factor ≤ 0.5 of DESIGN
 * §4), inserts and compacts, and on GB_TABLE_FULL from either (a key without room, or no empty
 * slot left) doubles the capacity and starts over (up to 2^31 slots). ids and dense_keys as in
 * gb_cl_hash_compact() (the same whatever capacity was used). On success *h holds the
 * table (gb_cl_hash_cleanup it, or pass it again); on failure it is released. */
gb_status gb_cl_hash_unique(gb_cl_graph *g, cl_mem keys, uint32_t n, uint32_t capacity, gb_cl_hash *h, cl_mem ids,
                            cl_mem dense_keys, uint32_t *count);

/* keys[i] = src[i] << 32 | dst[i] (n each), GB_KEY_EMPTY when either id is GB_ID_NONE: edge keys
 * for gb_cl_hash_unique(). */
gb_status gb_cl_edge_keys(gb_cl_graph *g, cl_mem src, cl_mem dst, uint32_t n, cl_mem keys);

/* Exclusive prefix sum of n uint from in to out (in == out allowed). When total is not NULL it
 * blocks and reads back the sum of all n. Temporary tile sums are allocated and released. */
gb_status gb_cl_scan(gb_cl_graph *g, cl_mem in, cl_mem out, uint32_t n, uint32_t *total);

/* CSR by segment: seg[0..n) gives each item's segment (< num_segments, or GB_ID_NONE for none).
 * Writes offsets[0..num_segments] (num_segments + 1 uint) and items[0..count) (room for n uint):
 * the item indices of segment s are items[offsets[s] .. offsets[s+1]), in increasing order.
 * Reads back *count (items with a segment; may be NULL). GB_RANGE (logged) when a segment id is
 * out of range. */
gb_status gb_cl_csr_build(gb_cl_graph *g, cl_mem seg, uint32_t n, uint32_t num_segments, cl_mem offsets,
                          cl_mem items, uint32_t *count);

/* Bytes that gb_cl_csr_build() moves through memory for n items and num_segments segments (the
 * partition's reads and writes, its piece starts, the bucket sort's reads and writes, the
 * offsets): what `gbgi bench kernels` divides by the time. */
double gb_cl_csr_bytes(uint32_t n, uint32_t num_segments);

/* out[k * words + c] = in[items[k] * words + c] for k < n: reorders per-item arrays into CSR
 * order (words 32-bit words per item: 1 for ids, 4 for a float4). */
gb_status gb_cl_csr_permute(gb_cl_graph *g, cl_mem in, cl_mem items, uint32_t n, uint32_t words, cl_mem out);

/* out[s * channels + c] = Σ_{k ∈ segment s} values[items[k] * channels + c], summed in CSR order
 * (bit-identical across runs and local sizes; no float atomics). */
gb_status gb_cl_segmented_sum(gb_cl_graph *g, cl_mem offsets, cl_mem items, uint32_t num_segments, cl_mem values,
                              uint32_t channels, cl_mem out);

/* One transfer slice (DESIGN §5) over a CSR of edges by source voxel: for v < num_voxels and
 * b < bins, y[v*bins + b] = Σ_{k ∈ [offsets[v], offsets[v+1])} w[k*bins + b] · x[col[k]*bins + colbin[k]],
 * all float4 (RGB + unused lane), col/colbin/w in CSR position order (gb_cl_csr_permute). Blocks
 * to read the status: GB_RANGE (logged) when some col ≥ num_voxels or colbin ≥ bins. */
gb_status gb_cl_transfer_sweep(gb_cl_graph *g, cl_mem offsets, cl_mem col, cl_mem colbin, cl_mem w, cl_mem x,
                               uint32_t num_voxels, uint32_t bins, cl_mem y);

#endif
