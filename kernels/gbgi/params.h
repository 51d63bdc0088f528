/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_PARAMS_H
#define GB_GBGI_PARAMS_H

#include "common/compat.h"

/* Parameters of one gbgi round (DESIGN §1, §7): the voxel grid, the counts, the scales and the
 * options that every stage reads, set by host/graph/round.c, shared by the host reference and
 * the kernels of gbgi/ (passed by value). */
typedef struct gb_gbgi_params {
    float cam[3];      /* row 0: grid origin = camera position */
    float h0;          /*        cell size at level 0 */
    float jitter[3];   /* row 1: grid offset, a fraction of the largest cell (per round) */
    float level_scale; /*        target cell size per unit camera distance (voxel_px × pixel angle) */
    gb_u32 num_records, num_voxels, num_nodes, num_edges; /* row 2 */
    gb_u32 num_samples, spp, gather_m, num_materials;     /* row 3 */
    float eb_scale;    /* row 4: half-encoded eb values are eb / eb_scale */
    float tb_scale;    /*        half-encoded tb values are tb / tb_scale */
    gb_u32 seed_lo, seed_hi;
    gb_u32 flags;      /* row 5: GB_GBGI_* */
    gb_u32 aa;         /*        camera samples per path sample (gbgi --aa) */
    gb_u32 refine;     /*        levels a disagreeing voxel is refined by (gb_gbgi_refine_test; 0 = off) */
    float ring_z2;     /*        gb_gbgi_ring_weight's threshold (GB_GBGI_RING_Z2, / round with --progressive) */
} gb_gbgi_params;      /* 96 bytes */

/* gb_gbgi_params.flags */
#define GB_GBGI_EXACT_GATHER 1u /* Lambertian pixels too gather sample by sample (no irradiance vector) */
#define GB_GBGI_BOX_FILTER 2u   /* irradiance vectors from the sample's own voxel only (no tent filter) */
#define GB_GBGI_SHARP_INDIRECT 4u /* the indirect part of the irradiance vectors from the voxel alone
                                   * (no 3×3×3 neighbourhood: gb_gbgi_neighbour_key) */
#define GB_GBGI_NO_RING 8u        /* ... from the 3×3×3 neighbourhood only, without the ring
                                   * around it (gb_gbgi_ring_weight) */

#endif
