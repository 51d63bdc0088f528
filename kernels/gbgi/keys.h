/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_KEYS_H
#define GB_GBGI_KEYS_H

#include "common/compat.h"
#include "common/pack.h"
#include "common/vec.h"
#include "gbgi/params.h"

/* Voxel keys (DESIGN §4), shared by the host reference and the kernels: a record's normal
 * bucket, the level and cell of its position (this is what decides a voxel's size), its key
 * (packed by common/pack.h), the octant of the refinement test (gbgi/refine.h), and the keys of
 * the 8 voxels around a point for the gather's tent filter. */

/* Normal bucket: the cube face of the dominant axis (6) × the signs of the two other
 * components (2×2) = 24 buckets, so the two sides of a thin wall (opposite faces) and the two
 * walls of a corner (different dominant axes) never share a voxel. */
GB_FN gb_u32 gb_normal_bucket(gb_vec3 n)
{
    float ax = gb_fabsf(n.x), ay = gb_fabsf(n.y), az = gb_fabsf(n.z);
    gb_u32 face, s0, s1;
    if (ax >= ay && ax >= az) {
        face = n.x >= 0.0f ? 0u : 1u;
        s0 = n.y >= 0.0f;
        s1 = n.z >= 0.0f;
    } else if (ay >= az) {
        face = n.y >= 0.0f ? 2u : 3u;
        s0 = n.x >= 0.0f;
        s1 = n.z >= 0.0f;
    } else {
        face = n.z >= 0.0f ? 4u : 5u;
        s0 = n.x >= 0.0f;
        s1 = n.y >= 0.0f;
    }
    return face * 4u + s0 * 2u + s1;
}

/* The continuous cell coordinates of pos at `level` (the cell is their floor): camera-relative,
 * in cells of h0·2^level, plus the round's jitter at that level; as gb_gbgi_voxel_cell. */
GB_FN void gb_gbgi_cell_coords(const gb_gbgi_params *p, gb_vec3 pos, gb_u32 level, float *cx, float *cy, float *cz)
{
    float dx = pos.x - p->cam[0], dy = pos.y - p->cam[1], dz = pos.z - p->cam[2];
    float inv_h = (1.0f / p->h0) * gb_pow2f(-(int)level);
    /* Jitter in cells at this level: the fractional part of the largest cell's offset. */
    float scale = gb_pow2f((int)(GB_PACK_LEVEL_MAX - level));
    float jx = p->jitter[0] * scale, jy = p->jitter[1] * scale, jz = p->jitter[2] * scale;
    jx -= gb_floorf(jx);
    jy -= gb_floorf(jy);
    jz -= gb_floorf(jz);
    *cx = dx * inv_h + jx;
    *cy = dy * inv_h + jy;
    *cz = dz * inv_h + jz;
}

/* The voxel grid coordinates of pos: its level and continuous cell coordinates c (the cell is
 * floor(c), its centre floor(c) + 0.5), refine levels finer than the camera distance asks for
 * (0: the voxel of DESIGN §4; a refined voxel of the disagreement test, gbgi/refine.h, is
 * 2^-refine of its size). Returns 0 when pos has no voxel (not finite, too far). */
GB_FN int gb_gbgi_voxel_cell(const gb_gbgi_params *p, gb_vec3 pos, gb_u32 refine, gb_u32 *level_out, float *cx,
                             float *cy, float *cz)
{
    float dx = pos.x - p->cam[0], dy = pos.y - p->cam[1], dz = pos.z - p->cam[2];
    float d2 = dx * dx + dy * dy + dz * dz;
    if (!(d2 < 1e30f))
        return 0;
    /* Cell size: about level_scale·dist, but at least dist/8192 so that camera-relative cell
     * indices stay inside the key's 2^14. Level = the first whose cell·√2 reaches the target. */
    float s = gb_fmaxf(p->level_scale, 1.0f / 8192.0f);
    float t2 = s * s * d2;
    /* Level = the number of levels l < 15 whose cell h0·2^l is still too small, 2·h_l² < t2
     * (monotone in l), found by a 4-step binary search. h_l = h0·2^l and 2·h_l² = (2·h0·h0)·4^l
     * are exact scalings by powers of two, so this gives the very level (and the same cell
     * sizes and jitter scale below) as doubling h level by level. */
    float c = 2.0f * p->h0 * p->h0;
    gb_u32 level = 0u;
    for (gb_u32 step = 8u; step > 0u; step >>= 1) {
        gb_u32 l = level + step;
        level = (l <= GB_PACK_LEVEL_MAX && c * gb_pow2f(2 * (int)(l - 1u)) < t2) ? l : level;
    }
    /* level - refine, or 0 (level is at most GB_PACK_LEVEL_MAX): in int, with refine clamped,
     * not as level > refine ? level - refine : 0u, which clang turns into llvm.usub.sat, an
     * intrinsic Oclgrind cannot run. */
    gb_u32 steps = refine < GB_PACK_LEVEL_MAX ? refine : GB_PACK_LEVEL_MAX;
    gb_i32 finer = (gb_i32)level - (gb_i32)steps;
    level = finer > 0 ? (gb_u32)finer : 0u;
    gb_gbgi_cell_coords(p, pos, level, cx, cy, cz);
    *level_out = level;
    return gb_fabsf(*cx) < 1e9f && gb_fabsf(*cy) < 1e9f && gb_fabsf(*cz) < 1e9f;
}

/* The voxel key of pos refine levels finer than DESIGN §4's (gb_gbgi_voxel_cell), GB_KEY_EMPTY
 * when out of range, and in *octant the octant of pos inside that voxel (bit 0: upper half in
 * x, 1: in y, 2: in z). Written with products only (no sqrt or log, whose OpenCL precision is
 * ulp-bounded; one division, of the round constant h0) and with contraction off, so that host
 * and device compute the very same keys. p by pointer: no copy of the 96-byte struct per record
 * where the compiler keeps it a call. */
GB_FN gb_u64 gb_gbgi_voxel_key_octant(const gb_gbgi_params *p, gb_vec3 pos, gb_vec3 n, gb_u32 material,
                                      gb_u32 refine, gb_u32 *octant)
{
    gb_u32 level;
    float cx, cy, cz;
    *octant = 0u;
    if (!gb_gbgi_voxel_cell(p, pos, refine, &level, &cx, &cy, &cz))
        return GB_KEY_EMPTY;
    float fx = gb_floorf(cx), fy = gb_floorf(cy), fz = gb_floorf(cz);
    *octant = (gb_u32)(cx - fx >= 0.5f) | (gb_u32)(cy - fy >= 0.5f) << 1 | (gb_u32)(cz - fz >= 0.5f) << 2;
    return gb_voxel_key_pack((gb_i32)fx, (gb_i32)fy, (gb_i32)fz, level, gb_normal_bucket(n), material);
}

GB_FN gb_u64 gb_gbgi_voxel_key_refined(const gb_gbgi_params *p, gb_vec3 pos, gb_vec3 n, gb_u32 material,
                                       gb_u32 refine)
{
    gb_u32 octant;
    return gb_gbgi_voxel_key_octant(p, pos, n, material, refine, &octant);
}

/* One record's term of gb_gbgi_plane_offset: the offset of pos from the centre of voxel key's
 * cell along n, in cells. */
GB_FN float gb_gbgi_plane_offset(const gb_gbgi_params *p, gb_u64 key, gb_vec3 pos, gb_vec3 n)
{
    float cx, cy, cz;
    gb_gbgi_cell_coords(p, pos, gb_voxel_key_level(key), &cx, &cy, &cz);
    return (cx - (float)gb_voxel_key_ix(key) - 0.5f) * n.x + (cy - (float)gb_voxel_key_iy(key) - 0.5f) * n.y +
           (cz - (float)gb_voxel_key_iz(key) - 0.5f) * n.z;
}

/* Voxel key of a point (DESIGN §4), GB_KEY_EMPTY when out of range. */
GB_FN gb_u64 gb_gbgi_voxel_key(const gb_gbgi_params *p, gb_vec3 pos, gb_vec3 n, gb_u32 material)
{
    return gb_gbgi_voxel_key_refined(p, pos, n, material, 0u);
}

/* The tent (trilinear) filter of the irradiance vectors at pos: the 8 voxels of the same level,
 * normal bucket and material whose centres surround pos, keys[k] (GB_KEY_EMPTY when out of
 * range) and weights w[k] (summing to 1). Where the voxel field is linear in space this removes
 * the box filter's O(cell) offset between a pixel's position and its voxel's centre; it averages
 * 8 voxels' samples instead of one. The caller skips the voxels that do not exist (or whose
 * irradiance vectors mean something else: split flag) and renormalises. Returns 0 when pos has
 * no voxel. The sample's own unrefined voxel is always one of the 8 (a refined voxel is not:
 * the callers keep its own vectors then). */
GB_FN int gb_gbgi_tent_corners(const gb_gbgi_params *p, gb_vec3 pos, gb_vec3 n, gb_u32 material, gb_u64 *keys,
                               float *w)
{
    gb_u32 level;
    float cx, cy, cz;
    if (!gb_gbgi_voxel_cell(p, pos, 0u, &level, &cx, &cy, &cz))
        return 0;
    float bx = gb_floorf(cx - 0.5f), by = gb_floorf(cy - 0.5f), bz = gb_floorf(cz - 0.5f);
    float tx = cx - 0.5f - bx, ty = cy - 0.5f - by, tz = cz - 0.5f - bz;
    gb_u32 bucket = gb_normal_bucket(n);
    for (int k = 0; k < 8; k++) {
        int dx = k & 1, dy = (k >> 1) & 1, dz = k >> 2;
        keys[k] = gb_voxel_key_pack((gb_i32)bx + dx, (gb_i32)by + dy, (gb_i32)bz + dz, level, bucket, material);
        w[k] = (dx ? tx : 1.0f - tx) * (dy ? ty : 1.0f - ty) * (dz ? tz : 1.0f - tz);
    }
    return 1;
}

#endif
