/* SPDX-License-Identifier: MIT */
#ifndef GB_BENCH_GRAPH_OMP_H
#define GB_BENCH_GRAPH_OMP_H

/* Plain C + OpenMP versions of the graph kernels, the host reference of `gbgi bench kernels`:
 * the same algorithms (64-bit CAS hash with linear probing, ids from a compaction over the
 * slots in order of fmix64, ordered segment sums, CSR sweep) on the same cores; the CSR
 * is a counting sort with sorted segments (the device's partitions into buckets and
 * counting-sorts each: the same result). They assume valid input (the device wrappers
 * validate); tables are the caller's. gb_omp_hash_insert returns 0, or -1 when the table is
 * full. */
#include <stdint.h>

int gb_omp_hash_insert(uint64_t *table, uint32_t mask, const uint64_t *keys, uint32_t n, uint32_t *rec_slot);
void gb_omp_hash_lookup(const uint64_t *table, uint32_t mask, const uint32_t *slot_ids, const uint64_t *keys,
                        uint32_t n, uint32_t *ids);
/* The compaction over the mask+1 slots (gb_cl_hash_compact, the same chunks): rank is scratch
 * of gb_hash_chunks(mask+1) (the chunks' counts, then their scan); writes slot_ids[mask+1] and
 * dense_keys; returns the distinct keys, mask+1 (and nothing written) when no slot is empty. */
uint32_t gb_omp_hash_compact(const uint64_t *table, uint32_t mask, uint32_t *rank, uint32_t *slot_ids,
                             uint64_t *dense_keys);
/* ids[i] = slot_ids[rec_slot[i]], 0xffffffff for none (gb_cl_hash_ids). */
void gb_omp_hash_ids(const uint32_t *rec_slot, const uint32_t *slot_ids, uint32_t n, uint32_t *ids);
void gb_omp_edge_keys(const uint32_t *src, const uint32_t *dst, uint32_t n, uint64_t *keys);
/* Exclusive scan (in == out allowed); returns the total. */
uint32_t gb_omp_scan(const uint32_t *in, uint32_t *out, uint32_t n);
/* offsets[num_segments+1], fill[num_segments] scratch, items[n]; returns count. */
uint32_t gb_omp_csr_build(const uint32_t *seg, uint32_t n, uint32_t num_segments, uint32_t *offsets, uint32_t *fill,
                          uint32_t *items);
void gb_omp_segmented_sum(const uint32_t *offsets, const uint32_t *items, uint32_t num_segments, const float *values,
                          uint32_t channels, float *out);
void gb_omp_transfer_sweep(const uint32_t *offsets, const uint32_t *col, const uint32_t *colbin, const float *w,
                           const float *x, uint32_t num_voxels, uint32_t bins, float *y);

#endif
