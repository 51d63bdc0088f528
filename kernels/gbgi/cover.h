/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_COVER_H
#define GB_GBGI_COVER_H

#include "common/compat.h"
#include "common/sampling.h"
#include "common/vec.h"

/* Light-sample coverage (DESIGN §6), shared by the host reference and gb_gbgi_cover
 * (gbgi/gather.cl). */

/* Coverage of a voxel's light samples (DESIGN §6). A record's light sample counts only above its
 * own surface: one below it is stored as zero (pass 1 traces no shadow ray into the surface).
 * Where the records' normals differ (bumps, facets, a terminator), a light direction near their
 * horizons is one that only some of them could see, and the primary gather's average over all of
 * them darkens every pixel that sees it (mesh_100k: 32-pixel blocks of its bumps 4-8% too
 * dark, in direct light too). Each light sample is weighed by the inverse of the share of the
 * voxel's records that could have seen it: (s+1)/(1 + #{k : n_k·ω_L > 0}) over a fixed subset
 * of s ≤ GB_COVER_S of the voxel's records and the record itself. The sum over the records is then the light over the union of
 * their hemispheres. A voxel whose subset shares the record's normal (the same octahedral code:
 * any flat surface) keeps a factor of exactly 1. The transfer (gb_gbgi_weights) evaluates each
 * record in its own frame and needs no such factor. */
#define GB_COVER_S 16u

/* The subset: records a + k·n/s (k < s) of the voxel's n in CSR order; ns[] their normals and
 * codes[] their octahedral codes. Returns s. */
GB_FN gb_u32 gb_cover_subset(const GB_GLOBAL gb_u32 *vox_recs, const GB_GLOBAL gb_u32 *n_oct, gb_u32 a, gb_u32 n,
                             gb_vec3 *ns, gb_u32 *codes)
{
    gb_u32 s = n < GB_COVER_S ? n : GB_COVER_S;
    for (gb_u32 k = 0; k < s; k++) {
        codes[k] = n_oct[vox_recs[a + (gb_u32)(((gb_u64)k * n) / s)]];
        ns[k] = gb_oct_decode(codes[k]);
    }
    return s;
}

/* Whether the subset's normals are all one (the same code): then a record of that normal has a
 * factor of 1 without a look at its direction. */
GB_FN int gb_cover_flat(const gb_u32 *codes, gb_u32 s)
{
    int flat = 1;
    for (gb_u32 k = 1; k < s; k++)
        flat &= codes[k] == codes[0];
    return flat;
}

/* The factor of one record's light sample (direction wl; own: the record's normal code). */
GB_FN float gb_cover_light(const gb_vec3 *ns, const gb_u32 *codes, gb_u32 s, gb_u32 own, gb_vec3 wl)
{
    int same = 1;
    float seen = 1.0f;
    for (gb_u32 k = 0; k < s; k++) {
        same &= codes[k] == own;
        seen += gb_vec3_dot(ns[k], wl) > 0.0f ? 1.0f : 0.0f;
    }
    return same ? 1.0f : (float)(s + 1u) / seen;
}

#endif
