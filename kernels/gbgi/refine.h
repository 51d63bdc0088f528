/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_REFINE_H
#define GB_GBGI_REFINE_H

#include "common/compat.h"
#include "common/pack.h"
#include "gbgi/params.h"
#include "gbgi/records.h"

/* The refinement test of DESIGN §4's voxels and each record's part in it, shared by the host
 * reference and the kernels (gb_gbgi_keys, gb_gbgi_refine_count, gb_gbgi_refine_flags in
 * gbgi/voxels.cl). */

/* Refinement (the voxels of a round adapt to what their records see): a voxel whose records
 * disagree about the light is split into voxels p->refine levels finer (--voxel-refine). The test:
 * cnt[k] records of the voxel and lit[k] of them lit (gb_gbgi_record_lit: its light sample is,
 * or, failing that, its continuation's next record's, so that surfaces lit only indirectly, as
 * a ceiling next to a lit room, separate too) in each of its 8 octants
 * (gb_gbgi_voxel_key_octant); refine when the lit fraction differs between the octants by
 * a chi-square test of homogeneity at p = 0.01 (2 × K table, K the occupied octants, K − 1
 * degrees of freedom), from GB_GBGI_REFINE_MIN records on. This is what a voxel straddling a
 * thin occluder or a sharp shadow edge looks like: lit records on one side, dark ones on the
 * other, which one shared estimate would blur into a bright or dark seam. The same test also
 * runs on direct[k], the records whose own light sample found the light (gb_gbgi_record_direct,
 * gb_gbgi_refine_voxel): where light arrives only through gaps (slats over a floor, a displaced
 * mesh shadowing itself), lit records on both sides of a shadow edge, through their
 * continuations, hide the difference (mesh_100k 96²/64 spp, four seeds: relMSE 7.7e-4 → 7.1e-4,
 * bias² 3.9e-4 → 3.3e-4; the other suite scenes within ±3% but tiny_light +6%).
 * p = 0.01, not 1e-4: a partition inside one half of a voxel leaves the octants 44% and 28% lit
 * (thin_walls), not significant at 1e-4; over the suite (96², equal time) p = 0.01 gives the
 * same time ratios (mean @64 0.23 against 0.22, @256 0.20 both) at a mean bias share of 0.10
 * against 0.13 (thin_walls 0.44 against 0.58, mesh_100k 0.26 against 0.38); at equal spp the
 * finer voxels cost 5–12% more variance on the mirror, spot, glossy and dim-light scenes.
 * In integers only (counts above 2^15 scaled down by a shift, in place), so that host and
 * device decide alike:
 *   χ² = Σ_k (N·m_k − n_k·M)² / (n_k·M·(N − M)) > crit  ⟺  16·Σ_k ⌊a_k²/n_k⌋ > crit16·M·(N − M). */
#define GB_GBGI_REFINE_MIN 16u

/* Whether record i's own light sample found the light (Ll ≠ 0). ll: 3 floats per record. */
GB_FN int gb_gbgi_record_direct(const GB_GLOBAL float *ll, gb_u32 i)
{
    return ll[3 * i] + ll[3 * i + 1] + ll[3 * i + 2] > 0.0f;
}

/* Whether record i of n is "lit" for the test: its light sample is (Ll ≠ 0), or its
 * continuation's next record's is. ll: 3 floats per record; mat: the records' material words. */
GB_FN int gb_gbgi_record_lit(const GB_GLOBAL float *ll, const GB_GLOBAL gb_u32 *mat, gb_u32 i, gb_u32 n)
{
    if (gb_gbgi_record_direct(ll, i))
        return 1;
    return (mat[i] & GB_REC_HAS_NEXT) && i + 1u < n && gb_gbgi_record_direct(ll, i + 1u);
}

/* Whether record i's continuation found its next record (a non-specular hit) within
 * GB_GBGI_NEAR cells of the record's voxel (key: its voxel key, whose level gives the cell edge;
 * GB_KEY_EMPTY: not near): what occluders as close as the voxel itself look like (the
 * underside of a shelf, a corner, a contact gap). pos: 3 floats per record. Squared lengths,
 * products only, as the keys. */
#define GB_GBGI_NEAR 1.0f /* ½: no effect on indirect_room, 2 and 4: less (README, item 2) */
GB_FN int gb_gbgi_record_near(const gb_gbgi_params *p, const GB_GLOBAL float *pos, const GB_GLOBAL gb_u32 *mat,
                              gb_u32 i, gb_u32 n, gb_u64 key)
{
    if (key == GB_KEY_EMPTY || !(mat[i] & GB_REC_HAS_NEXT) || i + 1u >= n)
        return 0;
    float h = GB_GBGI_NEAR * p->h0 * gb_pow2f((int)gb_voxel_key_level(key));
    float dx = pos[3 * i + 3] - pos[3 * i], dy = pos[3 * i + 4] - pos[3 * i + 1], dz = pos[3 * i + 5] - pos[3 * i + 2];
    return dx * dx + dy * dy + dz * dz < h * h;
}

GB_FN int gb_gbgi_refine_test(gb_u32 *cnt, gb_u32 *lit)
{
    /* χ² quantiles at p = 0.01 for 1..7 degrees of freedom, × 16 and rounded. */
    const gb_u64 crit16[8] = {0, 106, 147, 181, 212, 241, 269, 296};
    gb_u64 total = 0;
    for (int k = 0; k < 8; k++)
        total += cnt[k];
    if (total < GB_GBGI_REFINE_MIN)
        return 0;
    gb_u32 shift = 0u;
    while ((total >> shift) >= 32768u)
        shift++;
    gb_u64 N = 0, M = 0;
    int used = 0;
    for (int k = 0; k < 8; k++) {
        cnt[k] >>= shift;
        lit[k] >>= shift;
        N += cnt[k];
        M += lit[k];
        used += cnt[k] != 0u;
    }
    if (used < 2 || M == 0 || M >= N)
        return 0;
    gb_u64 sum = 0;
    for (int k = 0; k < 8; k++) {
        if (!cnt[k])
            continue;
        gb_u64 x = N * lit[k], y = (gb_u64)cnt[k] * M;
        gb_u64 a = x > y ? x - y : y - x;
        sum += a * a / cnt[k];
    }
    return 16u * sum > crit16[used - 1] * M * (N - M);
}

/* A record's refinement byte (gb_gbgi_keys): bits 0-2 its octant in its voxel, GB_OCT_LIT when
 * it is lit (gb_gbgi_record_lit), GB_OCT_DIRECT when its own light sample found the light
 * (gb_gbgi_record_direct), GB_OCT_NEAR when its continuation hit a surface within a cell
 * (gb_gbgi_record_near), GB_OCT_CHAIN when its Eb holds light found through a specular chain
 * that refracted (GB_REC_CHAIN_EMIT; gb_gbgi_irradiance). */
#define GB_OCT_LIT 8u
#define GB_OCT_DIRECT 16u
#define GB_OCT_NEAR 32u
#define GB_OCT_CHAIN 64u
#define GB_OCT_WIDE 128u /* GB_REC_WIDE_LIGHT: its light sample is bounce light (gb_gbgi_irradiance) */

/* Whether a voxel is refined, from its octant counts: records, lit ones (gb_gbgi_record_lit),
 * directly lit ones (GB_OCT_DIRECT) and those whose continuation hit a surface nearby
 * (GB_OCT_NEAR, gb_gbgi_record_near); any of the three tests splits it. The arrays are left as
 * they were. */
GB_FN int gb_gbgi_refine_voxel(const gb_u32 *cnt, const gb_u32 *lit, const gb_u32 *direct, const gb_u32 *near)
{
    gb_u32 c[8], l[8];
    for (int k = 0; k < 8; k++) {
        c[k] = cnt[k];
        l[k] = lit[k];
    }
    if (gb_gbgi_refine_test(c, l))
        return 1;
    for (int k = 0; k < 8; k++) {
        c[k] = cnt[k];
        l[k] = direct[k];
    }
    if (gb_gbgi_refine_test(c, l))
        return 1;
    for (int k = 0; k < 8; k++) {
        c[k] = cnt[k];
        l[k] = near[k];
    }
    return gb_gbgi_refine_test(c, l);
}

#endif
