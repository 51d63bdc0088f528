/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_IRRADIANCE_H
#define GB_GBGI_IRRADIANCE_H

#include "common/bsdf.h"
#include "common/compat.h"
#include "common/vec.h"

/* Irradiance vectors (DESIGN §6), shared by the host reference and the kernels
 * (gb_gbgi_irradiance, gb_gbgi_smooth, gb_gbgi_gather in gbgi/gather.cl): the direct ones and the
 * split gather's weights, the indirect (T, c) pairs and the turn of a neighbour's into a voxel's
 * frame, and where light found through refraction stays a voxel's own. */

/* Irradiance vectors (the linear gather of Lambertian pixels): for a voxel,
 *   G_c = 1/N Σ_i [ ω_L,i · Ll_i,c + ω_B,i · (1/q_B,i)(Eb_i,c + T_i,c·L[node_i]_c) ]
 * so that a Lambertian vertex x with normal n_x in the voxel gathers
 *   C_c = ρ_c/π · max(0, n_x · G_c)
 * in O(1) over all N samples instead of M of them. Exact where every sample direction is
 * above x's tangent plane (the voxel's records face the same side: their normals are stored
 * flipped toward ω_o, and the key's normal bucket keeps them within a cube-face quadrant). */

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

/* Light found through a refracting chain stays a voxel's own (sharp, a caustic) only where at
 * least GB_GBGI_CHAIN_MIN of its records found some; a voxel where a single record did (a rare
 * path through glass onto a wall: its own estimate is that one sample, a voxel-sized firefly)
 * averages it over the 3×3×3 neighbourhood with the bounce light. glass 256²/32 spp over four
 * seeds: relMSE 2.35e-3 (always its own) → 2.05e-3, bias² 1.31e-4 → 1.26e-4; a minimum of 3:
 * 2.05e-3 and 1.44e-4, 4: 2.04e-3 and 1.71e-4, 8: 2.21e-3 and 4.2e-4 (the caustic blurs). */
#define GB_GBGI_CHAIN_MIN 2u

#endif
