/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_GBGI_H
#define GB_COMMON_GBGI_H

#include "common/bsdf.h"
#include "common/compat.h"
#include "common/pack.h"
#include "common/vec.h"

/* Voxel normal buckets and direction bins (DESIGN §4–§5), shared by the host reference and the
 * kernels. */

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

/* 1 when the material is pure Lambert: its outgoing radiance has no direction, one bin. */
GB_FN int gb_bsdf_is_lambert(const gb_bsdf *b) { return (b->flags & GB_BSDF_LAMBERT) != 0u; }

/* Share of the glossy lobe in what a material reflects, below which its outgoing radiance is
 * treated as direction-free (one bin): the lobe's albedo estimate at cos θo = ½ against the
 * diffuse one (gb_bsdf_lobe_probs). A default glTF dielectric (F0 0.04 under a white diffuse
 * base) is ~7% glossy there: its voxels kept 9 bins at roughness 0.5 for a highlight that its
 * primary gather resolves exactly anyway. */
#define GB_BINS_GLOSSY_SHARE 0.15f

/* The same share, below which a gather splits: the diffuse lobe through the voxel's irradiance
 * vector weighted by the diffuse coupling g(μ), the glossy lobe through a few samples
 * (gbgi.cl's gb_gbgi_gather). A default glTF dielectric is 7% glossy at 60° over a white base,
 * 16% over a mid-grey texture. */
#define GB_SPLIT_GLOSSY_SHARE 0.3f

/* 1 for a material (not Lambert) with a diffuse lobe whose glossy lobe stays under
 * GB_SPLIT_GLOSSY_SHARE, and no glass: its pixels gather the split way. */
GB_FN int gb_bsdf_mostly_diffuse(const gb_bsdf *b)
{
    if (gb_bsdf_is_lambert(b) || !gb_bsdf_has_diffuse(b))
        return 0;
    float probs[3];
    gb_bsdf_lobe_probs(b, 0.5f, probs);
    return probs[0] < GB_SPLIT_GLOSSY_SHARE && probs[2] <= 0.0f;
}

/* Weight of a sample direction with cosine mu (against the voxel's normal) in the irradiance
 * vector of a mostly diffuse voxel whose representative BSDF is b: the diffuse coupling g(μ)
 * (gb_bsdf_eval_upper); a Lambertian voxel's samples weigh 1. */
GB_FN float gb_irradiance_weight(const gb_bsdf *b, float mu)
{
    return gb_bsdf_diffuse_g(b, gb_clampf(mu, 0.0f, 1.0f));
}

/* The weights of a sample that arrives from direction d at a record of normal nr in a voxel of
 * normal nv and representative BSDF fb, in the voxel's bounce-light sums (gb_gbgi_irradiance):
 * returned, the weight of its own-cosine sums, max(0, nr·d); in *ww, that of its world-direction
 * sums, 1. A mostly diffuse voxel (split) multiplies both by the diffuse coupling g
 * (gb_irradiance_weight) at the record's and at the voxel's normal; fb is not read otherwise. */
GB_FN float gb_gbgi_bounce_weights(const gb_bsdf *fb, int split, gb_vec3 nr, gb_vec3 nv, gb_vec3 d, float *ww)
{
    float c = gb_fmaxf(gb_vec3_dot(nr, d), 0.0f), wo = c;
    *ww = 1.0f;
    if (split) {
        wo *= gb_irradiance_weight(fb, c);
        *ww = gb_irradiance_weight(fb, gb_vec3_dot(nv, d));
    }
    return wo;
}

/* The linear gather of an irradiance vector (G_r, G_g, G_b) at normal n: max(0, n·G_c) per
 * channel; times ρ/π for Lambert, times gb_split_diffuse_kd for a split gather. */
GB_FN gb_vec3 gb_irradiance_at(gb_vec3 n, gb_vec3 gr, gb_vec3 gg, gb_vec3 gbl)
{
    return gb_v3(gb_fmaxf(gb_vec3_dot(n, gr), 0.0f), gb_fmaxf(gb_vec3_dot(n, gg), 0.0f),
                 gb_fmaxf(gb_vec3_dot(n, gbl), 0.0f));
}

/* The ω_o half of the diffuse lobe in a split gather: w_opaque·g(μo)/G/π, to multiply the base
 * colour and the irradiance (0 when ω_o is in the tangent plane or the lobe is empty). */
GB_FN float gb_split_diffuse_kd(const gb_bsdf_wo *c)
{
    return (c->ok && c->gmean > 0.0f) ? c->kd_o / c->gmean * GB_INV_PI : 0.0f;
}

/* Samples of the glossy lobe in a split gather: a quarter of --gather's M (at least 1), as
 * that lobe carries under GB_BINS_GLOSSY_SHARE of the light. */
GB_FN gb_u32 gb_split_gather_m(gb_u32 m) { return m >= 8u ? m / 4u : (m > 1u ? 2u : 1u); }

/* k of the k×k bins a material needs: 1 for Lambert and mostly diffuse materials; for glossy
 * lobes k grows with 1/α, so the bin count k² grows with 1/α² as DESIGN §5 asks (a bin is
 * about as wide as the lobe). */
GB_FN gb_u32 gb_bins_k(const gb_bsdf *b)
{
    if (gb_bsdf_is_lambert(b))
        return 1u;
    float probs[3];
    gb_bsdf_lobe_probs(b, 0.5f, probs);
    if (probs[0] < GB_BINS_GLOSSY_SHARE)
        return 1u;
    float k = 0.6f / gb_fmaxf(b->alpha, 1e-3f);
    return (gb_u32)gb_clampf(gb_floorf(k + 0.999f), 1.0f, 8.0f);
}

/* 0 when a surface reflects and transmits nothing (black, no specular layer, no glass: an
 * emitter of the usual glTF kind, a sky dome): a path ends there, with no record. Such records
 * shared their light samples with nobody (their voxels hold only their material) and cost a
 * shadow ray, a continuation and a voxel each: under a sky dome, most continuations ended on
 * it (session 10: 1.45M records and 92k voxels for 1M samples of a 128² view). */
GB_FN int gb_bsdf_scatters(const gb_bsdf *b)
{
    return gb_bsdf_has_spec(b) || gb_bsdf_w_glass(b) > 0.0f || gb_bsdf_has_diffuse(b);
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

/* Irradiance vectors (the linear gather of Lambertian pixels): for a voxel,
 *   G_c = 1/N Σ_i [ ω_L,i · Ll_i,c + ω_B,i · (1/q_B,i)(Eb_i,c + T_i,c·L[node_i]_c) ]
 * so that a Lambertian vertex x with normal n_x in the voxel gathers
 *   C_c = ρ_c/π · max(0, n_x · G_c)
 * in O(1) over all N samples instead of M of them. Exact where every sample direction is
 * above x's tangent plane (the voxel's records face the same side: their normals are stored
 * flipped toward ω_o, and the key's normal bucket keeps them within a cube-face quadrant). */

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

/* v turned by the rotation that takes the unit vector from onto to (about from × to); v itself
 * when they are opposite or within 0.26° (cos > 0.99999: a flat surface's voxels, whose mean
 * normals differ only by rounding). The indirect irradiance vectors of a voxel's neighbours are
 * turned into its own normal's frame before they are averaged (gb_gbgi_smooth, the tent filter):
 * light that arrived over several bounces is taken to move with the surface, so that a bump's
 * neighbour on its flank does not lend it light from below its horizon. */
GB_FN gb_vec3 gb_vec3_rotate_between(gb_vec3 v, gb_vec3 from, gb_vec3 to)
{
    float c = gb_vec3_dot(from, to);
    if (!(c > -0.999f) || c > 0.99999f)
        return v;
    gb_vec3 k = gb_vec3_cross(from, to);
    return gb_vec3_add(gb_vec3_add(gb_vec3_scale(v, c), gb_vec3_cross(k, v)),
                       gb_vec3_scale(k, gb_vec3_dot(k, v) / (1.0f + c)));
}

/* The indirect irradiance vectors (DESIGN §6), per channel a pair (T, c): c the mean of the
 * records' own irradiance (each continuation's radiance times the cosine at its own normal),
 * T the tangential part S − (n_v·S)·n_v of the mean in world directions S. A pixel of normal n
 * gathers max(0, c + n·T): exactly c when it faces as the voxel does, and the change of a
 * tilted pixel to first order. An average of world directions alone (n·S) lets the records
 * of a differently facing neighbour or facet lend their hemisphere's slice below the pixel's
 * horizon as negative light and miss the slice above it: a closed furnace with a corrugated
 * sheet (faces 40° apart) came out 10-15% dark. The emission that continuations found is
 * gathered here too, as its own (T, c) from the voxel's own records only (not averaged over
 * the neighbours: it is as sharp as direct light; averaged, glass's bias share at equal time
 * in the 256² suite rose from 0.05 to 0.20), and the light samples alone stay in the direct
 * vectors (world directions: a small light keeps its exact cosine across a bump). */
GB_FN gb_vec3 gb_tangential(gb_vec3 s, gb_vec3 n) { return gb_vec3_sub(s, gb_vec3_scale(n, gb_vec3_dot(n, s))); }

GB_FN gb_vec3 gb_indirect_at(gb_vec3 n, gb_vec3 tr, gb_vec3 tg, gb_vec3 tb, gb_vec3 c)
{
    return gb_v3(gb_fmaxf(c.x + gb_vec3_dot(n, tr), 0.0f), gb_fmaxf(c.y + gb_vec3_dot(n, tg), 0.0f),
                 gb_fmaxf(c.z + gb_vec3_dot(n, tb), 0.0f));
}

/* Parameters of one gbgi round, shared by the host reference and gbgi.cl (passed by value). */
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

/* Key of the neighbour (dx, dy, dz) ∈ {−1, 0, 1}³ of voxel key k: the same level, normal bucket
 * and material (GB_KEY_EMPTY beyond the key's range). The irradiance vectors' indirect part
 * (light that arrived over more than one bounce, smooth in space) is averaged over the records
 * of a voxel's 3×3×3 neighbourhood, the direct part stays the voxel's own. */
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

GB_FN gb_u64 gb_gbgi_neighbour_key(gb_u64 k, int dx, int dy, int dz)
{
    return gb_voxel_key_pack(gb_voxel_key_ix(k) + dx, gb_voxel_key_iy(k) + dy, gb_voxel_key_iz(k) + dz,
                             gb_voxel_key_level(k), gb_voxel_key_bucket(k), gb_voxel_key_material(k));
}

/* The voxel grid coordinates of pos: its level and continuous cell coordinates c (the cell is
 * floor(c), its centre floor(c) + 0.5), refine levels finer than the camera distance asks for
 * (0: the voxel of DESIGN §4; a refined voxel of the disagreement test below is 2^-refine of
 * its size). Returns 0 when pos has no voxel (not finite, too far). */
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

/* Light found through a refracting chain stays a voxel's own (sharp, a caustic) only where at
 * least GB_GBGI_CHAIN_MIN of its records found some; a voxel where a single record did (a rare
 * path through glass onto a wall: its own estimate is that one sample, a voxel-sized firefly)
 * averages it over the 3×3×3 neighbourhood with the bounce light. glass 256²/32 spp over four
 * seeds: relMSE 2.35e-3 (always its own) → 2.05e-3, bias² 1.31e-4 → 1.26e-4; a minimum of 3:
 * 2.05e-3 and 1.44e-4, 4: 2.04e-3 and 1.71e-4, 8: 2.21e-3 and 4.2e-4 (the caustic blurs). */
#define GB_GBGI_CHAIN_MIN 2u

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
