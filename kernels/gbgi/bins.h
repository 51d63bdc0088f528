/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_BINS_H
#define GB_GBGI_BINS_H

#include "common/bsdf.h"
#include "common/compat.h"
#include "common/vec.h"
#include "gbgi/lobes.h"

/* Direction bins (DESIGN §5): a node is a voxel and one of its outgoing-direction bins; how many
 * bins a material needs and where each one points, shared by the host reference and the kernels. */

/* Direction bins over a voxel's hemisphere: a k×k grid on the hemi-octahedral map of the local
 * frame (z = the voxel's mean normal). Directions below the hemisphere are mirrored into it. */
GB_FN gb_u32 gb_bin_index(gb_vec3 d, gb_u32 k)
{
    if (k <= 1u)
        return 0u;
    float l1 = gb_fabsf(d.x) + gb_fabsf(d.y) + gb_fabsf(d.z);
    float px = l1 > 0.0f ? d.x / l1 : 0.0f, py = l1 > 0.0f ? d.y / l1 : 0.0f;
    float u = 0.5f * (px + py + 1.0f), v = 0.5f * (px - py + 1.0f); /* [0, 1]² */
    gb_u32 iu = (gb_u32)gb_clampf(u * (float)k, 0.0f, (float)(k - 1u));
    gb_u32 iv = (gb_u32)gb_clampf(v * (float)k, 0.0f, (float)(k - 1u));
    return iv * k + iu;
}

/* Centre direction of bin b in the local frame (unit, z ≥ 0). */
GB_FN gb_vec3 gb_bin_center(gb_u32 b, gb_u32 k)
{
    if (k <= 1u)
        return gb_v3(0.0f, 0.0f, 1.0f);
    float u = ((float)(b % k) + 0.5f) / (float)k * 2.0f - 1.0f;
    float v = ((float)(b / k) + 0.5f) / (float)k * 2.0f - 1.0f;
    float px = 0.5f * (u + v), py = 0.5f * (u - v);
    float z = 1.0f - gb_fabsf(px) - gb_fabsf(py);
    return gb_vec3_normalize(gb_v3(px, py, gb_fmaxf(z, 0.0f)));
}

/* Share of the glossy lobe in what a material reflects, below which its outgoing radiance is
 * treated as direction-free (one bin): the lobe's albedo estimate at cos θo = ½ against the
 * diffuse one (gb_bsdf_lobe_probs). A default glTF dielectric (F0 0.04 under a white diffuse
 * base) is ~7% glossy there: its voxels kept 9 bins at roughness 0.5 for a highlight that its
 * primary gather resolves exactly anyway. */
#define GB_BINS_GLOSSY_SHARE 0.15f

/* k of the k×k bins a material needs: 1 for Lambert and mostly diffuse materials; for glossy
 * lobes k grows with 1/α, so the bin count k² grows with 1/α² as DESIGN §5 asks (a bin is
 * about as wide as the lobe). */
GB_FN gb_u32 gb_bins_k(const gb_bsdf *b)
{
    if (gb_bsdf_is_lambert(b))
        return 1u;
    float probs[3];
    gb_bsdf_lobe_probs(b, 0.5f, probs);
    /* A coat (voxelised only with --glossy-voxels) is a lobe as narrow as its α_c. */
    float alpha = gb_bsdf_has_coat(b) ? gb_fminf(b->alpha, b->clearcoat_alpha) : b->alpha;
    if (probs[0] < GB_BINS_GLOSSY_SHARE && !gb_bsdf_has_coat(b))
        return 1u;
    float k = 0.6f / gb_fmaxf(alpha, 1e-3f);
    return (gb_u32)gb_clampf(gb_floorf(k + 0.999f), 1.0f, 8.0f);
}

#endif
