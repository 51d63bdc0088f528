/* SPDX-License-Identifier: MIT */
#ifndef GB_TESTS_REF_GRAPH_H
#define GB_TESTS_REF_GRAPH_H

/* Serial host references of the graph kernels (STYLE B5): a plain hash and a stable counting
 * sort. The device's dense ids are canonical (the keys in order of fmix64: they depend on the
 * set of keys only, DESIGN §4), and gb_ref_unique computes the same ones by a sort, so ids are
 * compared directly as well as through order-free checks.
 * Arrays are the caller's. */
#include <stdint.h>

#include "core/status.h"

/* ids[i] = dense id of keys[i] (0xffffffff for 0xffff...ff, "no key"): the distinct keys in
 * order of gb_hash_fmix64, as gb_cl_hash_compact numbers them; dense_keys[id] = key, *count =
 * distinct keys. capacity (a power of two) is the device table's, for its full status only:
 * GB_TABLE_FULL when the keys leave no slot empty (or do not fit); GB_NOMEM when the scratch
 * table fails. */
gb_status gb_ref_unique(const uint64_t *keys, uint32_t n, uint32_t capacity, uint32_t *ids, uint64_t *dense_keys,
                        uint32_t *count);

/* Exclusive prefix sum; returns the total. */
uint32_t gb_ref_scan(const uint32_t *in, uint32_t *out, uint32_t n);

/* Stable counting sort of item indices by seg[i] (< num_segments or 0xffffffff = none):
 * offsets[num_segments + 1], items[count]; returns count. */
uint32_t gb_ref_csr(const uint32_t *seg, uint32_t n, uint32_t num_segments, uint32_t *offsets, uint32_t *items);

/* out[s*C + c] = Σ values[items[k]*C + c] over segment s, in k order. */
void gb_ref_segmented_sum(const uint32_t *offsets, const uint32_t *items, uint32_t num_segments, const float *values,
                          uint32_t channels, float *out);

/* The transfer sweep of DESIGN §5 with float[4] entries (see gb_cl_transfer_sweep). */
void gb_ref_transfer(const uint32_t *offsets, const uint32_t *col, const uint32_t *colbin, const float *w,
                     const float *x, uint32_t num_voxels, uint32_t bins, float *y);

#endif
