/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_NEIGHBOURS_H
#define GB_GBGI_NEIGHBOURS_H

#include "common/compat.h"
#include "common/pack.h"
#include "common/vec.h"

/* The neighbours that lend a voxel their indirect light (DESIGN §6): their keys, the lit test, the
 * cells the voxel's plane can cross and the ring with its weight, shared by the host reference
 * and the kernels (gb_gbgi_smooth and the tent filter in gbgi/gather.cl). */

/* Key of the neighbour (dx, dy, dz) ∈ {−1, 0, 1}³ of voxel key k: the same level, normal bucket
 * and material (GB_KEY_EMPTY beyond the key's range). The irradiance vectors' indirect part
 * (light that arrived over more than one bounce, smooth in space) is averaged over the records
 * of a voxel's 3×3×3 neighbourhood, the direct part stays the voxel's own. */
GB_FN gb_u64 gb_gbgi_neighbour_key(gb_u64 k, int dx, int dy, int dz)
{
    return gb_voxel_key_pack(gb_voxel_key_ix(k) + dx, gb_voxel_key_iy(k) + dy, gb_voxel_key_iz(k) + dz,
                             gb_voxel_key_level(k), gb_voxel_key_bucket(k), gb_voxel_key_material(k));
}

/* Whether a neighbour (nu records, lu of them lit: gb_gbgi_record_lit) sees the light like the
 * voxel itself (nv, lv): a 2×2 chi-square test of homogeneity at p = 0.01 (one degree of
 * freedom, 6.63; thin_walls 96²/16 spp over four seeds: relMSE 5.4e-3 against 5.8e-3 at
 * p = 10⁻³, 8.7e-3 without the test; bleeding unchanged). A neighbour across a thin occluder (the dark side of a partition next to its
 * lit side, the partition on the cells' boundary so that no voxel straddles it) disagrees and
 * lends its indirect light to nobody there. Counts are small integers in floats: the same
 * arithmetic on the host and the device. */
GB_FN int gb_gbgi_lit_agree(float nv, float lv, float nu, float lu)
{
    float n = nv + nu, l = lv + lu;
    if (!(l > 0.0f) || !(l < n))
        return 1;
    float d = lv * nu - lu * nv;
    return n * d * d <= 6.63f * (nv * nu) * (l * (n - l));
}

/* The ring: the voxels at Chebyshev distance 2 around a voxel (the 5×5×5 block less the
 * 3×3×3 one; same level, normal bucket, material and split flag, and lit alike) also lend it
 * their indirect light where they agree with it: as Lepski's method (intersection of
 * confidence intervals) widens a kernel estimate's window while the wider estimate stays
 * within the noise of the narrower one. The test compares the mean of the records' own
 * irradiance (gb_vec3_luminance of each record's own-cosine weighted bounce light) over the ring,
 * s_r/n_r, with the 3×3×3 one's, s_i/n_i, against their standard errors from the sums of
 * squares q: weight 1 while the difference² is within z2 = GB_GBGI_RING_Z2 (z = 2) variances,
 * falling linearly to 0 at twice that (a soft edge: a rounding difference between the host's
 * float and the device's half-encoded records moves the weight a little, never 0 to 1).
 * Consistent: the test's power grows with the records, so the ring is dropped where the light
 * varies as soon as the samples can tell. Where light is smooth (ground under a sky, a
 * corridor's walls) it cuts the variance of the bounce light by up to 2.8× (25 voxels of a
 * plane against 9). With --progressive, round k (from 1) tests at z2 = GB_GBGI_RING_Z2 / k:
 * each round's test has only its own records' power, so the bias it lets through (up to about
 * z·σ of one round) must shrink like the average's noise, σ/√k, for the average to converge;
 * at a fixed z2 thin_walls 96² (8 spp rounds) stalled at relMSE 1.9e-3 at 512 spp and 1.75e-3
 * at 2048 (1.30e-3 at 512 without the ring). */
#define GB_GBGI_RING_Z2 4.0f
GB_FN float gb_gbgi_ring_weight(float z2, float n_i, float s_i, float q_i, float n_r, float s_r, float q_r)
{
    if (!(n_r > 0.0f) || !(n_i > 0.0f))
        return 0.0f;
    float m_i = s_i / n_i, m_r = s_r / n_r;
    float var = gb_fmaxf(q_i / n_i - m_i * m_i, 0.0f) / n_i + gb_fmaxf(q_r / n_r - m_r * m_r, 0.0f) / n_r;
    float d2 = (m_r - m_i) * (m_r - m_i), t = z2 * var;
    if (d2 <= t)
        return 1.0f;
    return d2 >= 2.0f * t ? 0.0f : 2.0f - d2 / t;
}

/* Whether the neighbour cell at offset (dx, dy, dz) can hold the voxel's surface: the plane of
 * normal n (the voxel's mean normal) at offset o from the cell's centre along n, in cells (the
 * mean over its records: gb_gbgi_plane_offset), crosses the cells whose centres lie within
 * h = (|nx| + |ny| + |nz|)/2 of it, plus a quarter cell for curvature. The others are not
 * looked up (gb_gbgi_smooth): on a wall, 9 of the 27 cells of the 3×3×3 block and 16 of the
 * 98 of the ring, where 125 lookups cost 4× the 27 (PoCL). */
GB_FN int gb_gbgi_slab_cell(int dx, int dy, int dz, gb_vec3 n, float o)
{
    float d = (float)dx * n.x + (float)dy * n.y + (float)dz * n.z - o;
    return gb_fabsf(d) <= 0.5f * (gb_fabsf(n.x) + gb_fabsf(n.y) + gb_fabsf(n.z)) + 0.25f;
}

/* The ring: the offsets at Chebyshev distance 2, the 5×5×5 block less the 3×3×3 one, 98 cells
 * in the order of the 5×5×5 block (dx fastest, then dy, then dz), each packed as (dx + 2) |
 * (dy + 2) << 3 | (dz + 2) << 6 (gb_gbgi_ring_cell). A table rather than a test on each of
 * the 125: a third of gb_gbgi_smooth went to enumerating and rejecting cells (perf annotate). */
#define GB_GBGI_RING_CELLS 98
GB_CONSTANT gb_u16 gb_gbgi_ring[GB_GBGI_RING_CELLS] = {
    0, 1, 2, 3, 4, 8, 9, 10, 11, 12, 16, 17, 18, 19,
    20, 24, 25, 26, 27, 28, 32, 33, 34, 35, 36, 64, 65, 66,
    67, 68, 72, 76, 80, 84, 88, 92, 96, 97, 98, 99, 100, 128,
    129, 130, 131, 132, 136, 140, 144, 148, 152, 156, 160, 161, 162, 163,
    164, 192, 193, 194, 195, 196, 200, 204, 208, 212, 216, 220, 224, 225,
    226, 227, 228, 256, 257, 258, 259, 260, 264, 265, 266, 267, 268, 272,
    273, 274, 275, 276, 280, 281, 282, 283, 284, 288, 289, 290, 291, 292};

/* Ring cell i (< GB_GBGI_RING_CELLS) as its offset. */
GB_FN void gb_gbgi_ring_cell(int i, int *dx, int *dy, int *dz)
{
    int c = (int)gb_gbgi_ring[i];
    *dx = (c & 7) - 2;
    *dy = ((c >> 3) & 7) - 2;
    *dz = (c >> 6) - 2;
}

#endif
