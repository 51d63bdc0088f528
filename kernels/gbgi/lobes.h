/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_LOBES_H
#define GB_GBGI_LOBES_H

#include "common/bsdf.h"
#include "common/compat.h"

/* What gbgi makes of a material's lobes, shared by the host reference and the kernels: pure
 * Lambert, or mostly diffuse (gathered split: DESIGN §6). Pass 1 (gbgi/records.h), the direction
 * bins (gbgi/bins.h) and the gather (gbgi/irradiance.h) decide from these. */

/* 1 when the material is pure Lambert: its outgoing radiance has no direction, one bin. */
GB_FN int gb_bsdf_is_lambert(const gb_bsdf *b) { return (b->flags & GB_BSDF_LAMBERT) != 0u; }

/* The share of the glossy lobe (as GB_BINS_GLOSSY_SHARE, gbgi/bins.h), below which a gather
 * splits: the diffuse lobe through the voxel's irradiance vector weighted by the diffuse coupling
 * g(μ), the glossy lobe through a few samples (gb_gbgi_gather, gbgi/gather.cl). A default glTF
 * dielectric is 7% glossy at 60° over a white base, 16% over a mid-grey texture. */
#define GB_SPLIT_GLOSSY_SHARE 0.3f

/* 1 for a material (not Lambert) with a diffuse lobe whose glossy lobe stays under
 * GB_SPLIT_GLOSSY_SHARE, and no glass: its pixels gather the split way. */
GB_FN int gb_bsdf_mostly_diffuse(const gb_bsdf *b)
{
    /* A clearcoat is a glossy lobe over everything, not split off the diffuse part. */
    if (gb_bsdf_is_lambert(b) || !gb_bsdf_has_diffuse(b) || gb_bsdf_has_coat(b))
        return 0;
    float probs[3];
    gb_bsdf_lobe_probs(b, 0.5f, probs);
    return probs[0] < GB_SPLIT_GLOSSY_SHARE && probs[2] <= 0.0f;
}

#endif
