/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_RECORDS_H
#define GB_GBGI_RECORDS_H

#include "common/bsdf.h"
#include "common/compat.h"
#include "common/vec.h"
#include "gbgi/lobes.h"

/* Hit records (DESIGN §3), shared by pass 1 (host/graph/pass1.c), the host reference and the
 * kernels: which vertices become records, the flags of a record's material word, the camera-only
 * samples, the packed albedo and the bound on a continuation reused at another vertex. */

/* 0 when a surface reflects and transmits nothing (black, no specular layer, no glass: an
 * emitter of the usual glTF kind, a sky dome): a path ends there, with no record. Such records
 * shared their light samples with nobody (their voxels hold only their material) and cost a
 * shadow ray, a continuation and a voxel each: under a sky dome, most continuations ended on
 * it (before commit 1bc6620: 1.45M records and 92k voxels for 1M samples of a 128² view). */
GB_FN int gb_bsdf_scatters(const gb_bsdf *b)
{
    return gb_bsdf_base_scatters(b) || gb_bsdf_has_coat(b);
}

/* 1 when a vertex with this BSDF is near-specular: it continues the camera chain with plain
 * path tracing instead of being voxelised (DESIGN §3), because its lobe is narrower than any
 * direction bin, or because it has a delta lobe; and, unless glossy_voxels, because its glossy
 * lobe carries GB_SPLIT_GLOSSY_SHARE or more of what it reflects (a metal, a plastic over a
 * dark base) at any roughness. Such a voxel's few direction bins are not direction-free
 * enough: a room of rough metal walls (128², 32 spp, two seeds) voxelised at roughness 0.6, 0.8
 * and 1 (k = 2, 1, 1 bins a side) had bias shares of 0.31, 0.61 and 0.66 (its diffuse ceiling
 * ~10% dark), and at roughness 0.4–0.5 the gather's reuse across ω_o made fireflies (relMSE
 * 3× pt's at equal spp); traced through, relMSE 2.4× lower, about equal, 1.2× and 6× lower
 * in 26–40% less time. (The suite's glossy_metal: +5% relMSE at equal time, its roughness-0.7 sphere now
 * traced.) */
GB_FN int gb_bsdf_is_near_specular(const gb_bsdf *b, float alpha_min, int glossy_voxels)
{
    if (gb_bsdf_is_lambert(b))
        return 0;
    if (b->alpha < gb_fmaxf(alpha_min, GB_ALPHA_DELTA) || b->transmission > 0.0f)
        return 1;
    if (gb_bsdf_has_coat(b) && b->clearcoat_alpha < gb_fmaxf(alpha_min, GB_ALPHA_DELTA))
        return 1;
    return !glossy_voxels && !gb_bsdf_mostly_diffuse(b);
}

/* Record flags (bits 16.. of a record's material word; the low 16 bits are the material id). */
#define GB_REC_HAS_NEXT (1u << 16) /* the continuation reached the next record (index + 1) */
#define GB_REC_PRIMARY (1u << 17)  /* first non-specular vertex of a camera path */
#define GB_REC_CHAIN_EMIT (1u << 18) /* its Eb holds light found through a chain that refracted */
#define GB_REC_WIDE_LIGHT (1u << 19) /* its light sample's pdf is below GB_GBGI_WIDE_PDF */

/* A light sample of solid-angle pdf below GB_GBGI_WIDE_PDF (an area light wider than about
 * 1/GB_GBGI_WIDE_PDF sr seen from the record, ½ sr: a sky dome, a ceiling-sized panel) lights
 * a voxel as smoothly as bounce light does, and is averaged over the 3×3×3 neighbourhood with
 * it (gb_gbgi_irradiance) instead of staying the voxel's own; narrower lights (and punctual
 * ones) keep their sharp shadows. 256², 32 spp, four seeds, relMSE without → with (pdf below
 * 1, 2, 4): large_dim_light 5.13e-4 → 3.69e-4, 3.10e-4, 3.01e-4 (bias² 1.2e-5 → 1.2, 1.2,
 * 1.1e-5); indirect_room 1.95e-3 → 1.85e-3, 1.83e-3, 1.83e-3 (bias² 2.0e-4 → 2.2e-4);
 * bleeding at 4: 3.06e-4 → 3.02e-4 but bias² 2.9e-6 → 4.9e-6 (walls near its light); the
 * other scenes have no such light below 4. A held-out ground under a sky dome, 128²: 1.34e-3
 * → 1.00e-3. */
#define GB_GBGI_WIDE_PDF 2.0f
#define GB_REC_MAT_MASK 0xffffu

/* A pixel sample's first record is a camera-only ("query") record, index q in the round's query
 * records, when its first index is GB_SAMPLE_QUERY | q (GB_ID_NONE has this bit too: test for
 * it first). Camera-only samples trace the camera ray (and any specular chain) to their first
 * non-specular vertex and gather there from the voxel its key finds; they add nothing to the
 * voxels (gbgi --aa). Real records are therefore numbered below 2^31. */
#define GB_SAMPLE_QUERY 0x80000000u

/* A record's albedo (the base colour after textures) in 32 bits: 10 bits per channel, linear,
 * for the voxel's mean albedo (the representative BSDF of textured materials). */
GB_FN gb_u32 gb_albedo_pack(gb_vec3 c)
{
    gb_u32 r = (gb_u32)(gb_clampf(c.x, 0.0f, 1.0f) * 1023.0f + 0.5f);
    gb_u32 g = (gb_u32)(gb_clampf(c.y, 0.0f, 1.0f) * 1023.0f + 0.5f);
    gb_u32 b = (gb_u32)(gb_clampf(c.z, 0.0f, 1.0f) * 1023.0f + 0.5f);
    return r | (g << 10) | (b << 20);
}
GB_FN gb_vec3 gb_albedo_unpack(gb_u32 a)
{
    return gb_v3((float)(a & 1023u) * (1.0f / 1023.0f), (float)((a >> 10) & 1023u) * (1.0f / 1023.0f),
                 (float)((a >> 20) & 1023u) * (1.0f / 1023.0f));
}

/* |cos|/q_B of a continuation reused at another vertex, bounded by the defensive bound 2π
 * (DESIGN §3: q_B ≥ cos/(2π) over the sampling vertex's hemisphere, so the vertex itself never
 * exceeds it). A neighbour whose normal differs sees directions near the sampler's horizon,
 * where the unbounded ratio would make the transfer operator's estimate diverge. */
GB_FN float gb_reuse_cos_over_q(float cos_abs, float inv_q) { return gb_fminf(cos_abs * inv_q, 2.0f * GB_PI); }

#endif
