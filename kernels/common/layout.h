/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_LAYOUT_H
#define GB_COMMON_LAYOUT_H

#include "common/compat.h"

/* Structs and constants shared by the host and the graph kernels. Structs are scalars in
 * explicit 16-byte rows (STYLE B2); host/cl/layout_check.c asserts their sizes in C11 and
 * tests/test_layout.c compares them with kernels/test/layout_probe.cl on the device. */

/* Kernel error codes, written to the kernels' last argument `__global gb_u32 *status` with
 * atomic_cmpxchg(status, 0, code) so that the first error wins; the host reads it after a pass. */
#define GB_KERR_OK 0u
#define GB_KERR_TABLE_FULL 1u /* a key found neither its slot nor an empty one */
#define GB_KERR_BAD_INDEX 2u  /* an id or index outside its array */
#define GB_KERR_KEY_RANGE 3u  /* a voxel key field outside the packing limits (common/pack.h) */

/* Elements each work-item scans serially in graph/scan.cl (a tile is local size × this), a
 * multiple of 4 (scan.cl reads uint4 vectors). 128 makes a work-group's work large enough that
 * PoCL's per-work-group cost (about 1 us) stays small, and 2^26 elements need two levels at a
 * local size of 64. */
#define GB_SCAN_ITEMS 128u

/* Parameters of one graph-kernel launch, passed by value. */
typedef struct gb_graph_params {
    gb_u32 n;            /* items of this launch (keys, records, segments or elements) */
    gb_u32 mask;         /* hash table capacity - 1 (capacity a power of two) */
    gb_u32 num_segments; /* CSR segments (rows) */
    gb_u32 num_channels; /* floats per item in segmented sums; bins per voxel in the sweep */
} gb_graph_params;       /* 16 bytes */

/* CSR by segment (graph/csr.cl): each work-item partitions a chunk of items stably into
 * buckets of 2^shift consecutive segment ids (a private counter per bucket), then each
 * bucket, small enough to stay in cache, is counting-sorted by one work-item. */
#define GB_CSR_MAX_BUCKETS 2048u
#define GB_CSR_DIRECT 1u /* flags: one bucket; the bucket sort reads the segment ids itself */

/* Parameters of the CSR kernels, passed by value. */
typedef struct gb_csr_params {
    gb_u32 n;            /* items */
    gb_u32 num_segments; /* valid segment ids are 0..num_segments-1; "none" sorts as num_segments */
    gb_u32 shift;        /* the bucket of sort key k is k >> shift */
    gb_u32 buckets;      /* (num_segments >> shift) + 1, at most GB_CSR_MAX_BUCKETS */
    gb_u32 chunk;        /* items per work-item of the partition: 2^chunk_bits */
    gb_u32 tiles;        /* its work-items: ceil(n / chunk) */
    gb_u32 flags;        /* GB_CSR_DIRECT */
    gb_u32 chunk_bits;   /* shift + chunk_bits <= 32: key in bucket and index in chunk share a word */
} gb_csr_params;         /* 32 bytes */

#endif
