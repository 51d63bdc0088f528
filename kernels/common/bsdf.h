/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_BSDF_H
#define GB_COMMON_BSDF_H

#include "common/compat.h"
#include "common/material.h"
#include "common/sampling.h"
#include "common/vec.h"

/* The glTF metallic-roughness BSDF of DESIGN §2, written once for host and device.
 *
 * All directions are unit vectors in the local shading frame: +z is the shading normal on the
 * geometric front side. wo points away from the surface toward the previous vertex; wi toward
 * the next. Reflective lobes are two-sided: when wo.z < 0 they are evaluated mirrored (the
 * normal flipped toward the incoming ray). The dielectric (transmission) lobe uses wo.z > 0 as
 * "outside" when GB_MAT_VOLUME is set; thin-walled otherwise (straight-through transmission).
 *
 * Model (glTF 2.0 Appendix B, KHR_materials_specular, KHR_materials_transmission, DESIGN §2):
 *   material = mix(mix(opaque, glass, transmission), metal, metallic)
 *   metal    = F_schlick(baseColor, 1; v·h) · D·G2/(4|cos o||cos i|)
 *   opaque   = f_diffuse + specular·F_d · D·G2/(4|cos o||cos i|),
 *              F_d = F_schlick(min(f0(ior)·specularColor, 1), 1; v·h); f_diffuse is glTF's
 *              (1 − specular·max F_d)·baseColor/π made energy-conserving (gb_bsdf_eval_upper)
 *   glass    = smooth dielectric whatever the roughness: mirror reflection with the exact
 *              unpolarised Fresnel F (pbrt FrDielectric, TIR included) and transmission with
 *              (1 − F)·baseColor; GB_MAT_VOLUME refracts (η = ior entering from wo.z > 0,
 *              1/ior from inside), else thin-walled (wi = −wo, single-interface F).
 * D is GGX with α = roughness², G2 the height-correlated Smith term; α < GB_ALPHA_DELTA makes
 * the GGX layer a mirror with F at v·h = cos θo.
 *
 * KHR_materials_clearcoat (gb_bsdf_add_coat) layers a GGX coat of IOR 1.5 over all of it, as
 * the extension specifies:
 *   coated   = (1 − c·F_c(μo))·material + c·F_c(μo)·D_c·G2_c/(4|cos o||cos i|),
 *   F_c(μo)  = Schlick with F0 0.04 at μo = |cos θo| (the extension's N·V, not V·H),
 * c = clearcoat, α_c = clearcoatRoughness² (a mirror below GB_ALPHA_DELTA); emission is
 * attenuated by the same 1 − c·F_c(μo) (host/trace/shade.c). The coat shares the shading
 * normal. Its albedo at μo is c·F_c(μo)·E_ss(α_c, μo) ≤ c·F_c(μo), so energy stays ≤ 1; the
 * mix weights depend on wo only, so a coated BSDF is not reciprocal (nor is the extension's). Transmission is not scaled by 1/η²: that factor
 * only matters for radiance that starts or ends inside a solid (it cancels on enter + exit),
 * and without it every weight stays ≤ 1. */

/* Material values at one surface point, after textures. */
typedef struct gb_bsdf {
    gb_vec3 base_color;
    float metallic;
    gb_vec3 specular_color;
    float specular;
    float alpha;        /* GGX α = roughness², clamped below at 0; α < GB_ALPHA_DELTA is a delta lobe */
    float transmission;
    float ior;
    gb_u32 flags;       /* GB_MAT_* */
    float clearcoat;    /* KHR_materials_clearcoat: 0 = no coat */
    float clearcoat_alpha; /* the coat's GGX α = clearcoatRoughness² */
    float pad0, pad1;
} gb_bsdf;

#define GB_ALPHA_DELTA 1e-3f

/* Internal gb_bsdf.flags bit set by gb_bsdf_make(): the BSDF is pure Lambert. */
#define GB_BSDF_LAMBERT 0x80000000u

#define GB_SAMPLE_DELTA 1u    /* drawn from a delta lobe: pdf is a discrete probability */
#define GB_SAMPLE_TRANSMIT 2u /* wi is on the other side of the surface from wo */

/* One sampled direction. The typedef is gb_bsdf_sampled, not gb_bsdf_sample: in C a typedef and
 * the function gb_bsdf_sample() cannot share a name (`struct gb_bsdf_sample s;` also works).
 * Conventions:
 * - non-delta sample (flags has no GB_SAMPLE_DELTA): pdf is the solid-angle pdf of wi under the
 *   whole mixture of non-delta lobes (== gb_bsdf_pdf(b, wo, wi), lobe choice included), and
 *   weight == gb_bsdf_eval(b, wo, wi)·|wi.z| / pdf exactly. Use pdf for MIS.
 * - delta sample (GB_SAMPLE_DELTA): pdf is the discrete probability of having chosen that delta
 *   lobe (and branch, for glass), weight is its contribution divided by that probability; do not
 *   MIS it (gb_bsdf_eval/gb_bsdf_pdf are 0 there).
 * - GB_SAMPLE_TRANSMIT: wi.z has the opposite sign of wo.z (only from the glass lobe). */
typedef struct gb_bsdf_sample {
    gb_vec3 wi;
    gb_vec3 weight; /* f·|cos θi| / pdf: the path throughput factor */
    float pdf;      /* solid-angle pdf (delta: probability of choosing that lobe) */
    gb_u32 flags;   /* GB_SAMPLE_* */
} gb_bsdf_sampled;

/* BSDF value f(wo, wi) of the non-delta lobes (delta lobes contribute nothing to eval). */
GB_FN gb_vec3 gb_bsdf_eval(const gb_bsdf *b, gb_vec3 wo, gb_vec3 wi);

/* gb_bsdf_eval() for one wo and many wi (the gathers and transfer weights of gbgi): the factors
 * that depend on wo alone are computed once by gb_bsdf_wo_make(); gb_bsdf_eval_wo(b, c, wi) then
 * returns exactly gb_bsdf_eval(b, wo, wi), bit for bit (the same float operations, in the same
 * order). */
typedef struct gb_bsdf_wo {
    gb_vec3 wo;      /* mirrored to wo.z > 0 (two-sided reflection) */
    gb_vec3 f0;      /* dielectric F0 (gb_bsdf_dielectric_f0) */
    float wo_z;      /* the caller's wo.z: wi must be on its side */
    float side;      /* −1 when wo was mirrored */
    float kd_o;      /* w_opaque · g(μo), the wo half of the diffuse coupling */
    float gmean;     /* G of the coupling */
    float g2_o;      /* 1 + Λ(wo) of the height-correlated G2 */
    float f0max;     /* largest channel of f0, for g(μi) */
    float tr;        /* roughness row of the albedo table and its weight */
    int row;
    int ok;          /* |wo.z| ≥ GB_COS_EPS */
    float coat_w;    /* the coat's weight c·F_c(μo) (gb_bsdf_coat_weight), 0 without a coat */
    float g2c_o;     /* 1 + Λ_c(wo) of the rough coat's G2 */
} gb_bsdf_wo;
GB_FN gb_bsdf_wo gb_bsdf_wo_make(const gb_bsdf *b, gb_vec3 wo);
GB_FN gb_vec3 gb_bsdf_eval_wo(const gb_bsdf *b, const gb_bsdf_wo *c, gb_vec3 wi);
/* The same with the diffuse lobe left out when diffuse is 0 (the glossy lobe alone). */
GB_FN gb_vec3 gb_bsdf_eval_wo_lobes(const gb_bsdf *b, const gb_bsdf_wo *c, gb_vec3 wi, int diffuse);

/* Solid-angle pdf with which gb_bsdf_sample() produces wi through a non-delta lobe (lobe
 * selection included); 0 for directions only a delta lobe reaches. */
GB_FN float gb_bsdf_pdf(const gb_bsdf *b, gb_vec3 wo, gb_vec3 wi);

/* Draws wi from the BSDF with three uniform numbers. Returns 0 (and leaves *s undefined) when
 * no direction could be drawn (absorbed); else fills *s with a finite weight. */
GB_FN int gb_bsdf_sample(const gb_bsdf *b, gb_vec3 wo, float u0, float u1, float u2, gb_bsdf_sampled *s);

/* 1 when every lobe of b is a delta (smooth mirror or smooth glass): such vertices are never
 * voxelised nor light-sampled. */
GB_FN int gb_bsdf_is_delta(const gb_bsdf *b);

/* Builds the BSDF of one surface point from glTF values (textures already multiplied in):
 * base colour and specular colour (linear), metallic, perceptual roughness (α = roughness²),
 * specularFactor, transmissionFactor, ior, GB_MAT_* flags. Inputs are clamped to their valid
 * ranges (NaN to the lower bound): base colour, metallic, roughness, specular and transmission to
 * [0, 1], ior to [1, 1000]. */
GB_FN gb_bsdf gb_bsdf_make(gb_vec3 base_color, float metallic, float roughness, gb_vec3 specular_color,
                           float specular, float transmission, float ior, gb_u32 flags);

/* Adds a KHR_materials_clearcoat layer to b (see the model above): clearcoat factor and
 * perceptual coat roughness (α_c = roughness²), both clamped to [0, 1] (NaN to 0). A factor of
 * 0 leaves b as it is. */
GB_FN void gb_bsdf_add_coat(gb_bsdf *b, float clearcoat, float roughness);

/* A cheap estimate of the directional albedo for |cos θo| = cos_o (Schlick at cos_o for the
 * specular layer, Fresnel-weighted diffuse and glass), for guiding and denoising features. */
GB_FN gb_vec3 gb_bsdf_albedo_hint(const gb_bsdf *b, float cos_o);

/* Defensive sampling of DESIGN §3 (gbgi pass 1): wi is drawn from ½ cosine hemisphere (on wo's
 * side) + ½ gb_bsdf_sample(). For a non-delta result pdf = ½ cos/π + ½ gb_bsdf_pdf() (==
 * gb_bsdf_pdf_defensive()) and weight = eval·|cos|/pdf (may be 0: the cosine half can pick a
 * direction where f = 0); a delta result has pdf ½·(choice probability), weight doubled.
 * Returns 0 when nothing was drawn. */
GB_FN int gb_bsdf_sample_defensive(const gb_bsdf *b, gb_vec3 wo, float u0, float u1, float u2, gb_bsdf_sampled *s);
GB_FN float gb_bsdf_pdf_defensive(const gb_bsdf *b, gb_vec3 wo, gb_vec3 wi);

/* IMPLEMENTATION BELOW (helper-owned) */

/* Numerical guards. A direction closer than GB_COS_EPS to the tangent plane (|cos θ| < 1e-6,
 * a solid angle of ~6e-6 sr) scatters nothing: it keeps 1/cos terms and Smith Λ finite without
 * any visible energy loss. */
#define GB_COS_EPS 1e-6f

/* Lower bound on the albedo estimate of a present specular lobe, relative to its weight, when
 * choosing lobes: Schlick's F can be 0 at normal incidence (black metal, specularColor 0)
 * although f is nonzero at other half vectors, and a lobe that is never chosen would be missed
 * by gb_bsdf_sample(). */
#define GB_LOBE_MIN_ESTIMATE 0.02f

GB_FN gb_bsdf gb_bsdf_make(gb_vec3 base_color, float metallic, float roughness, gb_vec3 specular_color,
                           float specular, float transmission, float ior, gb_u32 flags)
{
    gb_bsdf b;
    float r = gb_clampf(roughness, 0.0f, 1.0f);
    /* gb_clampf maps NaN to the lower bound (fmax/fmin return the non-NaN operand). */
    b.base_color = gb_v3(gb_clampf(base_color.x, 0.0f, 1.0f), gb_clampf(base_color.y, 0.0f, 1.0f),
                         gb_clampf(base_color.z, 0.0f, 1.0f));
    b.metallic = gb_clampf(metallic, 0.0f, 1.0f);
    b.specular_color = gb_v3(gb_clampf(specular_color.x, 0.0f, 1e6f), gb_clampf(specular_color.y, 0.0f, 1e6f),
                             gb_clampf(specular_color.z, 0.0f, 1e6f));
    b.specular = gb_clampf(specular, 0.0f, 1.0f);
    b.alpha = r * r;
    b.transmission = gb_clampf(transmission, 0.0f, 1.0f);
    /* KHR_materials_ior allows ior ≥ 1; below (or NaN) is treated as 1 (no interface). */
    b.ior = gb_clampf(ior, 1.0f, 1e3f);
    b.flags = flags & ~GB_BSDF_LAMBERT;
    b.clearcoat = b.clearcoat_alpha = b.pad0 = b.pad1 = 0.0f;
    /* Pure Lambert (specularFactor 0, no metal, no glass) takes the fast paths below: most of
     * a diffuse scene's shading, and the same values as the general code. */
    if (b.metallic <= 0.0f && b.transmission <= 0.0f && b.specular <= 0.0f)
        b.flags |= GB_BSDF_LAMBERT;
    return b;
}

GB_FN float gb_bsdf_mean3(gb_vec3 a) { return (a.x + a.y + a.z) * (1.0f / 3.0f); }

/* Lobe weights of the layered model (glTF Appendix B with KHR_materials_transmission):
 * material = mix(mix(opaque_dielectric, smooth_glass, transmission), metal, metallic). */
GB_FN float gb_bsdf_w_metal(const gb_bsdf *b) { return b->metallic; }
GB_FN float gb_bsdf_w_glass(const gb_bsdf *b) { return (1.0f - b->metallic) * b->transmission; }
GB_FN float gb_bsdf_w_opaque(const gb_bsdf *b) { return (1.0f - b->metallic) * (1.0f - b->transmission); }

/* Dielectric F0 of KHR_materials_specular: min(f0(ior) · specularColor, 1) per channel. */
GB_FN gb_vec3 gb_bsdf_dielectric_f0(const gb_bsdf *b)
{
    float f0 = gb_f0_from_ior(b->ior);
    return gb_v3(gb_fminf(f0 * b->specular_color.x, 1.0f), gb_fminf(f0 * b->specular_color.y, 1.0f),
                 gb_fminf(f0 * b->specular_color.z, 1.0f));
}

/* The Fresnel-weighted colour of the GGX specular layer at cos(v, h) = voh: metal
 * F(baseColor) plus the dielectric's specular · F(f0). This multiplies D·G2/(4 cos cos). */
GB_FN gb_vec3 gb_bsdf_spec_color(const gb_bsdf *b, float voh)
{
    gb_vec3 fm = gb_fresnel_schlick3(b->base_color, 1.0f, voh);
    gb_vec3 fd = gb_fresnel_schlick3(gb_bsdf_dielectric_f0(b), 1.0f, voh);
    return gb_vec3_add(gb_vec3_scale(fm, gb_bsdf_w_metal(b)), gb_vec3_scale(fd, gb_bsdf_w_opaque(b) * b->specular));
}

/* Directional albedo of the GGX layer (height-correlated Smith, F = 1): E_ss(r, μ) =
 * ∫ D G2 / (4 μo μi) μi dωi, and E_w5(r, μ), the same with the Schlick weight (1 − wo·h)^5, so
 * that the albedo with Schlick F0 (F90 = 1) is F0·(E_ss − E_w5) + E_w5. 33×33 entries over
 * roughness r = sqrt(α) = i/32 (rows) and x = sqrt(μ) = k/32 (columns, finer near grazing),
 * bilinear. Computed with 256² stratified VNDF samples per entry (weight G2/G1, error < 1e-4);
 * μ = 1e-4 stands for μ = 0; row r = 0 is exact (1 and (1−μ)^5). The *_avg tables are
 * ∫ E 2μ dμ of the bilinear interpolant itself (so the coupling below is exactly normalised
 * whatever the table error). test_bsdf_albedo_table recomputes entries independently. */
GB_CONSTANT float gb_ggx_ess_avg[33] = {
    1.000000f, 0.999995f, 0.999937f, 0.999717f, 0.999177f, 0.998105f, 0.996149f, 0.990898f, 0.987462f, 0.980429f, 0.972964f, 0.962946f, 0.951516f, 0.937451f, 0.921306f, 0.902906f, 0.882338f, 0.859665f, 0.835003f, 0.808493f, 0.780343f, 0.750779f, 0.720058f, 0.688463f, 0.656279f, 0.623798f, 0.591302f, 0.559059f, 0.527314f, 0.496286f, 0.466159f, 0.437090f, 0.409200f,
};
GB_CONSTANT float gb_ggx_ew5_avg[33] = {
    0.047782f, 0.047773f, 0.047672f, 0.047339f, 0.046660f, 0.045553f, 0.043995f, 0.042000f, 0.039708f, 0.037124f, 0.034393f, 0.031580f, 0.028776f, 0.026044f, 0.023437f, 0.020990f, 0.018724f, 0.016650f, 0.014770f, 0.013079f, 0.011568f, 0.010225f, 0.009036f, 0.007986f, 0.007062f, 0.006250f, 0.005537f, 0.004912f, 0.004363f, 0.003882f, 0.003460f, 0.003089f, 0.002763f,
};
GB_CONSTANT float gb_ggx_ess[1089] = {
    1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f,
    0.97922f, 0.89208f, 0.96457f, 0.99279f, 0.99788f, 0.99954f, 0.99980f, 0.99990f, 0.99994f, 0.99996f, 0.99998f, 0.99998f, 0.99999f, 0.99999f, 0.99999f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f,
    0.99478f, 0.95260f, 0.89208f, 0.92223f, 0.96457f, 0.98467f, 0.99279f, 0.99621f, 0.99788f, 0.99868f, 0.99954f, 0.99972f, 0.99981f, 0.99986f, 0.99990f, 0.99992f, 0.99994f, 0.99996f, 0.99997f, 0.99997f, 0.99998f, 0.99998f, 0.99999f, 0.99999f, 0.99999f, 0.99999f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f, 1.00000f,
    0.99769f, 0.97752f, 0.92511f, 0.89207f, 0.90600f, 0.93869f, 0.96456f, 0.97986f, 0.98820f, 0.99279f, 0.99540f, 0.99701f, 0.99788f, 0.99843f, 0.99897f, 0.99956f, 0.99969f, 0.99977f, 0.99982f, 0.99986f, 0.99989f, 0.99991f, 0.99993f, 0.99995f, 0.99996f, 0.99997f, 0.99997f, 0.99998f, 0.99999f, 0.99999f, 0.99999f, 1.00000f, 1.00000f,
    0.99870f, 0.98714f, 0.95258f, 0.91280f, 0.89203f, 0.89919f, 0.92217f, 0.94617f, 0.96453f, 0.97682f, 0.98465f, 0.98961f, 0.99279f, 0.99489f, 0.99621f, 0.99731f, 0.99789f, 0.99831f, 0.99870f, 0.99920f, 0.99960f, 0.99971f, 0.99977f, 0.99982f, 0.99986f, 0.99989f, 0.99992f, 0.99994f, 0.99996f, 0.99997f, 0.99998f, 0.99999f, 1.00000f,
    0.99917f, 0.99179f, 0.96821f, 0.93582f, 0.90636f, 0.89190f, 0.89581f, 0.91205f, 0.93211f, 0.95027f, 0.96446f, 0.97472f, 0.98190f, 0.98688f, 0.99033f, 0.99277f, 0.99453f, 0.99574f, 0.99670f, 0.99746f, 0.99790f, 0.99824f, 0.99856f, 0.99889f, 0.99942f, 0.99968f, 0.99978f, 0.99984f, 0.99988f, 0.99992f, 0.99995f, 0.99998f, 1.00000f,
    0.99942f, 0.99428f, 0.97734f, 0.95226f, 0.92464f, 0.90226f, 0.89146f, 0.89363f, 0.90541f, 0.92169f, 0.93823f, 0.95267f, 0.96424f, 0.97307f, 0.97964f, 0.98449f, 0.98805f, 0.99069f, 0.99269f, 0.99418f, 0.99532f, 0.99614f, 0.99696f, 0.99749f, 0.99783f, 0.99811f, 0.99837f, 0.99865f, 0.99899f, 0.99960f, 0.99982f, 0.99991f, 0.99997f,
    0.99957f, 0.99575f, 0.98294f, 0.96326f, 0.93955f, 0.91629f, 0.89849f, 0.88965f, 0.89060f, 0.89929f, 0.91236f, 0.92679f, 0.94049f, 0.95238f, 0.96213f, 0.96986f, 0.97588f, 0.98050f, 0.98408f, 0.98682f, 0.98892f, 0.99059f, 0.99186f, 0.99293f, 0.99367f, 0.99431f, 0.99499f, 0.99535f, 0.99557f, 0.99574f, 0.99587f, 0.99597f, 0.99606f,
    0.99966f, 0.99667f, 0.98655f, 0.97062f, 0.95049f, 0.92892f, 0.90973f, 0.89563f, 0.88869f, 0.88917f, 0.89578f, 0.90640f, 0.91888f, 0.93148f, 0.94312f, 0.95325f, 0.96174f, 0.96868f, 0.97425f, 0.97871f, 0.98225f, 0.98507f, 0.98733f, 0.98911f, 0.99059f, 0.99173f, 0.99278f, 0.99351f, 0.99411f, 0.99482f, 0.99541f, 0.99572f, 0.99593f,
    0.99972f, 0.99726f, 0.98898f, 0.97557f, 0.95829f, 0.93959f, 0.92085f, 0.90452f, 0.89272f, 0.88669f, 0.88657f, 0.89149f, 0.90000f, 0.91061f, 0.92194f, 0.93293f, 0.94298f, 0.95180f, 0.95932f, 0.96561f, 0.97080f, 0.97505f, 0.97853f, 0.98136f, 0.98367f, 0.98558f, 0.98711f, 0.98843f, 0.98943f, 0.99042f, 0.99110f, 0.99155f, 0.99188f,
    0.99976f, 0.99765f, 0.99055f, 0.97886f, 0.96421f, 0.94758f, 0.92995f, 0.91306f, 0.89909f, 0.88912f, 0.88393f, 0.88357f, 0.88744f, 0.89451f, 0.90364f, 0.91374f, 0.92396f, 0.93369f, 0.94256f, 0.95041f, 0.95720f, 0.96300f, 0.96789f, 0.97198f, 0.97540f, 0.97826f, 0.98065f, 0.98261f, 0.98429f, 0.98567f, 0.98687f, 0.98772f, 0.98870f,
    0.99978f, 0.99789f, 0.99154f, 0.98097f, 0.96835f, 0.95331f, 0.93690f, 0.92081f, 0.90589f, 0.89347f, 0.88480f, 0.88014f, 0.87950f, 0.88246f, 0.88828f, 0.89609f, 0.90504f, 0.91440f, 0.92363f, 0.93233f, 0.94027f, 0.94737f, 0.95360f, 0.95900f, 0.96364f, 0.96760f, 0.97097f, 0.97382f, 0.97624f, 0.97832f, 0.98006f, 0.98155f, 0.98261f,
    0.99980f, 0.99803f, 0.99213f, 0.98261f, 0.97111f, 0.95718f, 0.94224f, 0.92665f, 0.91176f, 0.89831f, 0.88733f, 0.87956f, 0.87523f, 0.87429f, 0.87646f, 0.88128f, 0.88802f, 0.89599f, 0.90458f, 0.91330f, 0.92177f, 0.92974f, 0.93705f, 0.94364f, 0.94948f, 0.95462f, 0.95909f, 0.96297f, 0.96633f, 0.96923f, 0.97174f, 0.97386f, 0.97579f,
    0.99981f, 0.99810f, 0.99240f, 0.98368f, 0.97281f, 0.95993f, 0.94575f, 0.93102f, 0.91621f, 0.90238f, 0.89011f, 0.88023f, 0.87304f, 0.86895f, 0.86785f, 0.86946f, 0.87336f, 0.87906f, 0.88604f, 0.89383f, 0.90195f, 0.91004f, 0.91785f, 0.92519f, 0.93196f, 0.93811f, 0.94363f, 0.94854f, 0.95288f, 0.95669f, 0.96004f, 0.96295f, 0.96549f,
    0.99981f, 0.99810f, 0.99242f, 0.98422f, 0.97363f, 0.96150f, 0.94799f, 0.93372f, 0.91926f, 0.90526f, 0.89228f, 0.88096f, 0.87183f, 0.86516f, 0.86116f, 0.85981f, 0.86085f, 0.86398f, 0.86884f, 0.87501f, 0.88203f, 0.88954f, 0.89719f, 0.90475f, 0.91202f, 0.91888f, 0.92524f, 0.93106f, 0.93634f, 0.94108f, 0.94532f, 0.94910f, 0.95248f,
    0.99980f, 0.99806f, 0.99224f, 0.98433f, 0.97392f, 0.96207f, 0.94900f, 0.93513f, 0.92088f, 0.90680f, 0.89338f, 0.88114f, 0.87052f, 0.86195f, 0.85559f, 0.85163f, 0.84995f, 0.85051f, 0.85298f, 0.85704f, 0.86237f, 0.86864f, 0.87551f, 0.88270f, 0.88996f, 0.89708f, 0.90393f, 0.91041f, 0.91646f, 0.92205f, 0.92716f, 0.93180f, 0.93598f,
    0.99979f, 0.99797f, 0.99189f, 0.98409f, 0.97379f, 0.96200f, 0.94906f, 0.93534f, 0.92115f, 0.90697f, 0.89321f, 0.88028f, 0.86861f, 0.85853f, 0.85031f, 0.84412f, 0.84009f, 0.83812f, 0.83816f, 0.83996f, 0.84327f, 0.84786f, 0.85342f, 0.85966f, 0.86632f, 0.87320f, 0.88009f, 0.88685f, 0.89336f, 0.89956f, 0.90539f, 0.91082f, 0.91586f,
    0.99978f, 0.99785f, 0.99160f, 0.98355f, 0.97318f, 0.96124f, 0.94820f, 0.93447f, 0.92022f, 0.90586f, 0.89177f, 0.87827f, 0.86571f, 0.85443f, 0.84468f, 0.83667f, 0.83055f, 0.82633f, 0.82403f, 0.82353f, 0.82469f, 0.82729f, 0.83113f, 0.83596f, 0.84154f, 0.84766f, 0.85410f, 0.86069f, 0.86728f, 0.87376f, 0.88003f, 0.88603f, 0.89173f,
    0.99976f, 0.99769f, 0.99123f, 0.98274f, 0.97212f, 0.95989f, 0.94669f, 0.93268f, 0.91820f, 0.90355f, 0.88903f, 0.87499f, 0.86166f, 0.84937f, 0.83833f, 0.82876f, 0.82082f, 0.81461f, 0.81016f, 0.80744f, 0.80640f, 0.80689f, 0.80878f, 0.81186f, 0.81594f, 0.82084f, 0.82636f, 0.83230f, 0.83852f, 0.84486f, 0.85121f, 0.85747f, 0.86353f,
    0.99974f, 0.99750f, 0.99076f, 0.98174f, 0.97077f, 0.95813f, 0.94449f, 0.93010f, 0.91520f, 0.90012f, 0.88512f, 0.87046f, 0.85639f, 0.84315f, 0.83098f, 0.82005f, 0.81053f, 0.80253f, 0.79612f, 0.79134f, 0.78816f, 0.78652f, 0.78633f, 0.78745f, 0.78976f, 0.79307f, 0.79723f, 0.80207f, 0.80744f, 0.81319f, 0.81917f, 0.82527f, 0.83141f,
    0.99972f, 0.99729f, 0.99020f, 0.98069f, 0.96917f, 0.95592f, 0.94172f, 0.92680f, 0.91133f, 0.89570f, 0.88008f, 0.86474f, 0.84989f, 0.83575f, 0.82251f, 0.81034f, 0.79939f, 0.78978f, 0.78159f, 0.77489f, 0.76969f, 0.76597f, 0.76368f, 0.76275f, 0.76308f, 0.76455f, 0.76703f, 0.77040f, 0.77449f, 0.77919f, 0.78435f, 0.78986f, 0.79561f,
    0.99970f, 0.99705f, 0.98955f, 0.97947f, 0.96725f, 0.95341f, 0.93845f, 0.92287f, 0.90671f, 0.89036f, 0.87402f, 0.85790f, 0.84223f, 0.82715f, 0.81287f, 0.79953f, 0.78725f, 0.77616f, 0.76634f, 0.75786f, 0.75075f, 0.74504f, 0.74070f, 0.73770f, 0.73598f, 0.73545f, 0.73603f, 0.73761f, 0.74008f, 0.74333f, 0.74724f, 0.75169f, 0.75659f,
    0.99967f, 0.99678f, 0.98882f, 0.97807f, 0.96510f, 0.95050f, 0.93472f, 0.91837f, 0.90139f, 0.88422f, 0.86704f, 0.85005f, 0.83346f, 0.81742f, 0.80208f, 0.78758f, 0.77404f, 0.76155f, 0.75021f, 0.74007f, 0.73119f, 0.72360f, 0.71729f, 0.71225f, 0.70846f, 0.70587f, 0.70441f, 0.70402f, 0.70461f, 0.70610f, 0.70838f, 0.71136f, 0.71497f,
    0.99964f, 0.99650f, 0.98801f, 0.97651f, 0.96279f, 0.94734f, 0.93059f, 0.91334f, 0.89542f, 0.87733f, 0.85921f, 0.84127f, 0.82369f, 0.80662f, 0.79020f, 0.77454f, 0.75976f, 0.74594f, 0.73314f, 0.72145f, 0.71090f, 0.70153f, 0.69334f, 0.68636f, 0.68055f, 0.67590f, 0.67237f, 0.66991f, 0.66846f, 0.66797f, 0.66835f, 0.66955f, 0.67148f,
    0.99961f, 0.99619f, 0.98713f, 0.97480f, 0.96025f, 0.94386f, 0.92615f, 0.90784f, 0.88894f, 0.86981f, 0.85064f, 0.83165f, 0.81300f, 0.79485f, 0.77730f, 0.76048f, 0.74446f, 0.72932f, 0.71515f, 0.70197f, 0.68985f, 0.67880f, 0.66885f, 0.66001f, 0.65227f, 0.64562f, 0.64004f, 0.63551f, 0.63197f, 0.62939f, 0.62772f, 0.62691f, 0.62688f,
    0.99958f, 0.99586f, 0.98618f, 0.97308f, 0.95754f, 0.94015f, 0.92140f, 0.90193f, 0.88195f, 0.86168f, 0.84139f, 0.82128f, 0.80151f, 0.78220f, 0.76349f, 0.74547f, 0.72821f, 0.71179f, 0.69626f, 0.68168f, 0.66806f, 0.65544f, 0.64383f, 0.63325f, 0.62369f, 0.61515f, 0.60761f, 0.60105f, 0.59545f, 0.59078f, 0.58701f, 0.58408f, 0.58196f,
    0.99954f, 0.99551f, 0.98517f, 0.97125f, 0.95470f, 0.93621f, 0.91634f, 0.89565f, 0.87451f, 0.85302f, 0.83154f, 0.81024f, 0.78928f, 0.76879f, 0.74887f, 0.72963f, 0.71113f, 0.69343f, 0.67659f, 0.66064f, 0.64561f, 0.63151f, 0.61835f, 0.60615f, 0.59489f, 0.58459f, 0.57521f, 0.56676f, 0.55920f, 0.55252f, 0.54669f, 0.54167f, 0.53745f,
    0.99950f, 0.99514f, 0.98409f, 0.96931f, 0.95167f, 0.93206f, 0.91101f, 0.88904f, 0.86666f, 0.84391f, 0.82120f, 0.79865f, 0.77643f, 0.75469f, 0.73354f, 0.71306f, 0.69332f, 0.67436f, 0.65624f, 0.63898f, 0.62259f, 0.60710f, 0.59251f, 0.57881f, 0.56600f, 0.55408f, 0.54303f, 0.53283f, 0.52348f, 0.51493f, 0.50719f, 0.50021f, 0.49398f,
    0.99946f, 0.99475f, 0.98297f, 0.96725f, 0.94856f, 0.92774f, 0.90543f, 0.88215f, 0.85846f, 0.83442f, 0.81039f, 0.78653f, 0.76303f, 0.74003f, 0.71762f, 0.69589f, 0.67491f, 0.65471f, 0.63534f, 0.61682f, 0.59915f, 0.58236f, 0.56644f, 0.55137f, 0.53716f, 0.52378f, 0.51123f, 0.49949f, 0.48852f, 0.47832f, 0.46886f, 0.46012f, 0.45207f,
    0.99942f, 0.99434f, 0.98191f, 0.96514f, 0.94529f, 0.92324f, 0.89964f, 0.87501f, 0.84994f, 0.82457f, 0.79917f, 0.77398f, 0.74918f, 0.72489f, 0.70121f, 0.67824f, 0.65602f, 0.63460f, 0.61402f, 0.59430f, 0.57543f, 0.55743f, 0.54028f, 0.52398f, 0.50851f, 0.49386f, 0.47999f, 0.46690f, 0.45455f, 0.44293f, 0.43201f, 0.42176f, 0.41216f,
    0.99938f, 0.99392f, 0.98080f, 0.96299f, 0.94193f, 0.91858f, 0.89364f, 0.86765f, 0.84115f, 0.81440f, 0.78761f, 0.76109f, 0.73496f, 0.70936f, 0.68442f, 0.66020f, 0.63677f, 0.61417f, 0.59243f, 0.57156f, 0.55157f, 0.53245f, 0.51420f, 0.49680f, 0.48022f, 0.46446f, 0.44947f, 0.43525f, 0.42176f, 0.40897f, 0.39685f, 0.38538f, 0.37454f,
    0.99933f, 0.99347f, 0.97964f, 0.96075f, 0.93846f, 0.91380f, 0.88748f, 0.86008f, 0.83212f, 0.80396f, 0.77579f, 0.74789f, 0.72041f, 0.69352f, 0.66732f, 0.64188f, 0.61727f, 0.59353f, 0.57069f, 0.54875f, 0.52771f, 0.50758f, 0.48834f, 0.46997f, 0.45244f, 0.43574f, 0.41983f, 0.40469f, 0.39029f, 0.37658f, 0.36356f, 0.35117f, 0.33941f,
    0.99928f, 0.99301f, 0.97843f, 0.95841f, 0.93490f, 0.90888f, 0.88115f, 0.85231f, 0.82289f, 0.79330f, 0.76373f, 0.73444f, 0.70564f, 0.67746f, 0.65002f, 0.62339f, 0.59764f, 0.57281f, 0.54892f, 0.52598f, 0.50400f, 0.48296f, 0.46285f, 0.44364f, 0.42532f, 0.40785f, 0.39121f, 0.37536f, 0.36027f, 0.34590f, 0.33224f, 0.31923f, 0.30685f,
};
GB_CONSTANT float gb_ggx_ew5[1089] = {
    1.00000f, 0.99513f, 0.98062f, 0.95682f, 0.92428f, 0.88375f, 0.83615f, 0.78257f, 0.72420f, 0.66231f, 0.59822f, 0.53326f, 0.46872f, 0.40582f, 0.34566f, 0.28922f, 0.23730f, 0.19052f, 0.14928f, 0.11378f, 0.08403f, 0.05982f, 0.04078f, 0.02640f, 0.01603f, 0.00898f, 0.00453f, 0.00198f, 0.00071f, 0.00018f, 0.00003f, 0.00000f, 0.00000f,
    0.95405f, 0.87482f, 0.94129f, 0.94781f, 0.92116f, 0.88265f, 0.83553f, 0.78218f, 0.72394f, 0.66213f, 0.59809f, 0.53317f, 0.46866f, 0.40578f, 0.34563f, 0.28921f, 0.23729f, 0.19051f, 0.14927f, 0.11378f, 0.08403f, 0.05982f, 0.04078f, 0.02640f, 0.01603f, 0.00898f, 0.00453f, 0.00198f, 0.00071f, 0.00018f, 0.00003f, 0.00000f, 0.00000f,
    0.91513f, 0.88176f, 0.83480f, 0.85902f, 0.87703f, 0.86072f, 0.82366f, 0.77507f, 0.71943f, 0.65910f, 0.59633f, 0.53196f, 0.46781f, 0.40519f, 0.34524f, 0.28895f, 0.23714f, 0.19043f, 0.14924f, 0.11377f, 0.08404f, 0.05984f, 0.04081f, 0.02642f, 0.01605f, 0.00900f, 0.00454f, 0.00199f, 0.00071f, 0.00018f, 0.00003f, 0.00000f, 0.00000f,
    0.85151f, 0.83807f, 0.80248f, 0.77993f, 0.78635f, 0.79368f, 0.78096f, 0.74837f, 0.70221f, 0.64769f, 0.58826f, 0.52644f, 0.46396f, 0.40251f, 0.34350f, 0.28799f, 0.23657f, 0.19012f, 0.14911f, 0.11376f, 0.08409f, 0.05993f, 0.04090f, 0.02651f, 0.01612f, 0.00905f, 0.00458f, 0.00201f, 0.00072f, 0.00019f, 0.00003f, 0.00000f, 0.00000f,
    0.78092f, 0.77440f, 0.75429f, 0.73004f, 0.71533f, 0.71253f, 0.70934f, 0.69411f, 0.66381f, 0.62106f, 0.56981f, 0.51357f, 0.45506f, 0.39643f, 0.33926f, 0.28509f, 0.23468f, 0.18897f, 0.14851f, 0.11360f, 0.08421f, 0.06013f, 0.04113f, 0.02673f, 0.01631f, 0.00919f, 0.00468f, 0.00207f, 0.00075f, 0.00020f, 0.00003f, 0.00000f, 0.00000f,
    0.70899f, 0.70541f, 0.69335f, 0.67584f, 0.65805f, 0.64512f, 0.63645f, 0.62581f, 0.60692f, 0.57714f, 0.53735f, 0.49013f, 0.43839f, 0.38472f, 0.33124f, 0.27963f, 0.23120f, 0.18687f, 0.14736f, 0.11304f, 0.08397f, 0.06016f, 0.04131f, 0.02698f, 0.01661f, 0.00945f, 0.00487f, 0.00219f, 0.00082f, 0.00023f, 0.00004f, 0.00000f, 0.00000f,
    0.63878f, 0.63654f, 0.62864f, 0.61628f, 0.60118f, 0.58606f, 0.57269f, 0.55994f, 0.54441f, 0.52265f, 0.49300f, 0.45579f, 0.41275f, 0.36610f, 0.31806f, 0.27056f, 0.22516f, 0.18307f, 0.14513f, 0.11188f, 0.08356f, 0.06019f, 0.04160f, 0.02734f, 0.01689f, 0.00968f, 0.00504f, 0.00231f, 0.00090f, 0.00029f, 0.00007f, 0.00001f, 0.00000f,
    0.57210f, 0.57053f, 0.56487f, 0.55571f, 0.54360f, 0.52969f, 0.51525f, 0.50073f, 0.48517f, 0.46662f, 0.44323f, 0.41408f, 0.37947f, 0.34061f, 0.29923f, 0.25712f, 0.21593f, 0.17700f, 0.14138f, 0.10976f, 0.08256f, 0.05992f, 0.04170f, 0.02765f, 0.01727f, 0.01003f, 0.00533f, 0.00250f, 0.00099f, 0.00031f, 0.00007f, 0.00001f, 0.00000f,
    0.51003f, 0.50883f, 0.50446f, 0.49723f, 0.48736f, 0.47528f, 0.46172f, 0.44717f, 0.43161f, 0.41435f, 0.39426f, 0.37040f, 0.34240f, 0.31058f, 0.27594f, 0.23978f, 0.20355f, 0.16857f, 0.13596f, 0.10656f, 0.08091f, 0.05928f, 0.04170f, 0.02795f, 0.01771f, 0.01046f, 0.00567f, 0.00275f, 0.00115f, 0.00040f, 0.00011f, 0.00002f, 0.00000f,
    0.45312f, 0.45213f, 0.44859f, 0.44253f, 0.43421f, 0.42384f, 0.41166f, 0.39803f, 0.38315f, 0.36688f, 0.34876f, 0.32823f, 0.30486f, 0.27859f, 0.24984f, 0.21939f, 0.18830f, 0.15769f, 0.12861f, 0.10191f, 0.07824f, 0.05798f, 0.04128f, 0.02805f, 0.01803f, 0.01085f, 0.00602f, 0.00301f, 0.00131f, 0.00049f, 0.00014f, 0.00003f, 0.00000f,
    0.40155f, 0.40069f, 0.39767f, 0.39241f, 0.38523f, 0.37617f, 0.36534f, 0.35294f, 0.33917f, 0.32409f, 0.30758f, 0.28942f, 0.26934f, 0.24721f, 0.22319f, 0.19768f, 0.17137f, 0.14509f, 0.11970f, 0.09599f, 0.07461f, 0.05601f, 0.04043f, 0.02789f, 0.01824f, 0.01120f, 0.00637f, 0.00329f, 0.00150f, 0.00059f, 0.00019f, 0.00005f, 0.00001f,
    0.35527f, 0.35450f, 0.35183f, 0.34712f, 0.34082f, 0.33278f, 0.32310f, 0.31197f, 0.29945f, 0.28567f, 0.27069f, 0.25444f, 0.23684f, 0.21783f, 0.19748f, 0.17600f, 0.15380f, 0.13147f, 0.10964f, 0.08897f, 0.07004f, 0.05330f, 0.03904f, 0.02737f, 0.01823f, 0.01144f, 0.00667f, 0.00356f, 0.00169f, 0.00070f, 0.00024f, 0.00006f, 0.00001f,
    0.31406f, 0.31336f, 0.31094f, 0.30671f, 0.30102f, 0.29379f, 0.28512f, 0.27510f, 0.26380f, 0.25134f, 0.23781f, 0.22326f, 0.20771f, 0.19115f, 0.17367f, 0.15541f, 0.13662f, 0.11769f, 0.09907f, 0.08127f, 0.06476f, 0.04996f, 0.03714f, 0.02648f, 0.01797f, 0.01152f, 0.00690f, 0.00379f, 0.00188f, 0.00081f, 0.00030f, 0.00008f, 0.00001f,
    0.27761f, 0.27695f, 0.27473f, 0.27092f, 0.26569f, 0.25912f, 0.25129f, 0.24225f, 0.23206f, 0.22084f, 0.20868f, 0.19566f, 0.18186f, 0.16734f, 0.15217f, 0.13649f, 0.12048f, 0.10439f, 0.08855f, 0.07333f, 0.05908f, 0.04615f, 0.03481f, 0.02522f, 0.01744f, 0.01142f, 0.00701f, 0.00397f, 0.00204f, 0.00092f, 0.00035f, 0.00010f, 0.00002f,
    0.24552f, 0.24491f, 0.24284f, 0.23937f, 0.23452f, 0.22853f, 0.22140f, 0.21323f, 0.20402f, 0.19392f, 0.18299f, 0.17135f, 0.15909f, 0.14629f, 0.13305f, 0.11949f, 0.10574f, 0.09200f, 0.07850f, 0.06550f, 0.05328f, 0.04210f, 0.03217f, 0.02367f, 0.01666f, 0.01113f, 0.00700f, 0.00408f, 0.00216f, 0.00102f, 0.00041f, 0.00012f, 0.00002f,
    0.21741f, 0.21683f, 0.21488f, 0.21169f, 0.20717f, 0.20168f, 0.19517f, 0.18773f, 0.17939f, 0.17028f, 0.16046f, 0.15005f, 0.13914f, 0.12782f, 0.11621f, 0.10440f, 0.09252f, 0.08073f, 0.06918f, 0.05807f, 0.04760f, 0.03798f, 0.02937f, 0.02191f, 0.01568f, 0.01068f, 0.00686f, 0.00410f, 0.00225f, 0.00110f, 0.00045f, 0.00015f, 0.00002f,
    0.19286f, 0.19231f, 0.19045f, 0.18750f, 0.18332f, 0.17822f, 0.17224f, 0.16545f, 0.15787f, 0.14962f, 0.14078f, 0.13145f, 0.12172f, 0.11170f, 0.10147f, 0.09114f, 0.08083f, 0.07064f, 0.06072f, 0.05120f, 0.04224f, 0.03397f, 0.02654f, 0.02004f, 0.01455f, 0.01009f, 0.00662f, 0.00405f, 0.00228f, 0.00115f, 0.00049f, 0.00016f, 0.00003f,
    0.17148f, 0.17095f, 0.16918f, 0.16642f, 0.16255f, 0.15777f, 0.15225f, 0.14604f, 0.13912f, 0.13163f, 0.12365f, 0.11527f, 0.10658f, 0.09766f, 0.08863f, 0.07956f, 0.07056f, 0.06173f, 0.05316f, 0.04497f, 0.03728f, 0.03018f, 0.02377f, 0.01815f, 0.01335f, 0.00940f, 0.00628f, 0.00393f, 0.00227f, 0.00118f, 0.00053f, 0.00018f, 0.00003f,
    0.15289f, 0.15238f, 0.15069f, 0.14808f, 0.14448f, 0.13998f, 0.13488f, 0.12916f, 0.12282f, 0.11601f, 0.10878f, 0.10123f, 0.09343f, 0.08549f, 0.07748f, 0.06949f, 0.06160f, 0.05390f, 0.04648f, 0.03941f, 0.03278f, 0.02667f, 0.02116f, 0.01629f, 0.01212f, 0.00865f, 0.00587f, 0.00375f, 0.00222f, 0.00118f, 0.00054f, 0.00019f, 0.00004f,
    0.13676f, 0.13626f, 0.13464f, 0.13216f, 0.12879f, 0.12455f, 0.11981f, 0.11452f, 0.10869f, 0.10246f, 0.09589f, 0.08906f, 0.08205f, 0.07494f, 0.06782f, 0.06075f, 0.05381f, 0.04707f, 0.04061f, 0.03448f, 0.02875f, 0.02349f, 0.01873f, 0.01453f, 0.01091f, 0.00788f, 0.00543f, 0.00353f, 0.00213f, 0.00117f, 0.00055f, 0.00020f, 0.00004f,
    0.12277f, 0.12228f, 0.12072f, 0.11834f, 0.11516f, 0.11118f, 0.10672f, 0.10182f, 0.09644f, 0.09072f, 0.08473f, 0.07852f, 0.07220f, 0.06582f, 0.05946f, 0.05318f, 0.04705f, 0.04113f, 0.03548f, 0.03015f, 0.02518f, 0.02063f, 0.01652f, 0.01289f, 0.00975f, 0.00711f, 0.00496f, 0.00328f, 0.00202f, 0.00113f, 0.00055f, 0.00021f, 0.00004f,
    0.11064f, 0.11016f, 0.10864f, 0.10636f, 0.10334f, 0.09960f, 0.09536f, 0.09081f, 0.08582f, 0.08055f, 0.07506f, 0.06941f, 0.06368f, 0.05793f, 0.05223f, 0.04663f, 0.04120f, 0.03598f, 0.03102f, 0.02636f, 0.02204f, 0.01809f, 0.01453f, 0.01139f, 0.00867f, 0.00638f, 0.00450f, 0.00301f, 0.00188f, 0.00107f, 0.00054f, 0.00021f, 0.00004f,
    0.10013f, 0.09965f, 0.09817f, 0.09597f, 0.09308f, 0.08955f, 0.08549f, 0.08127f, 0.07661f, 0.07174f, 0.06668f, 0.06151f, 0.05630f, 0.05110f, 0.04597f, 0.04097f, 0.03613f, 0.03151f, 0.02714f, 0.02306f, 0.01928f, 0.01585f, 0.01276f, 0.01004f, 0.00768f, 0.00569f, 0.00404f, 0.00274f, 0.00174f, 0.00101f, 0.00051f, 0.00021f, 0.00005f,
    0.09102f, 0.09054f, 0.08909f, 0.08694f, 0.08417f, 0.08081f, 0.07693f, 0.07297f, 0.06861f, 0.06408f, 0.05941f, 0.05467f, 0.04991f, 0.04519f, 0.04056f, 0.03606f, 0.03175f, 0.02764f, 0.02378f, 0.02018f, 0.01688f, 0.01388f, 0.01119f, 0.00883f, 0.00678f, 0.00505f, 0.00362f, 0.00247f, 0.00159f, 0.00094f, 0.00049f, 0.00020f, 0.00005f,
    0.08312f, 0.08263f, 0.08120f, 0.07910f, 0.07642f, 0.07321f, 0.06952f, 0.06574f, 0.06167f, 0.05745f, 0.05311f, 0.04873f, 0.04437f, 0.04007f, 0.03587f, 0.03182f, 0.02795f, 0.02429f, 0.02086f, 0.01769f, 0.01478f, 0.01215f, 0.00981f, 0.00775f, 0.00597f, 0.00446f, 0.00322f, 0.00222f, 0.00144f, 0.00086f, 0.00046f, 0.00020f, 0.00005f,
    0.07626f, 0.07576f, 0.07434f, 0.07228f, 0.06967f, 0.06658f, 0.06308f, 0.05944f, 0.05563f, 0.05165f, 0.04761f, 0.04357f, 0.03955f, 0.03562f, 0.03180f, 0.02814f, 0.02466f, 0.02138f, 0.01833f, 0.01552f, 0.01295f, 0.01065f, 0.00859f, 0.00680f, 0.00525f, 0.00394f, 0.00285f, 0.00198f, 0.00130f, 0.00079f, 0.00042f, 0.00019f, 0.00005f,
    0.07030f, 0.06979f, 0.06837f, 0.06633f, 0.06379f, 0.06080f, 0.05745f, 0.05394f, 0.05035f, 0.04659f, 0.04282f, 0.03906f, 0.03536f, 0.03175f, 0.02826f, 0.02494f, 0.02180f, 0.01886f, 0.01613f, 0.01363f, 0.01137f, 0.00933f, 0.00753f, 0.00596f, 0.00461f, 0.00347f, 0.00252f, 0.00176f, 0.00116f, 0.00071f, 0.00039f, 0.00017f, 0.00005f,
    0.06511f, 0.06459f, 0.06316f, 0.06114f, 0.05864f, 0.05574f, 0.05252f, 0.04912f, 0.04573f, 0.04217f, 0.03865f, 0.03514f, 0.03170f, 0.02837f, 0.02518f, 0.02216f, 0.01931f, 0.01666f, 0.01422f, 0.01199f, 0.00998f, 0.00819f, 0.00660f, 0.00523f, 0.00404f, 0.00305f, 0.00222f, 0.00156f, 0.00104f, 0.00064f, 0.00036f, 0.00016f, 0.00005f,
    0.06059f, 0.06005f, 0.05861f, 0.05660f, 0.05414f, 0.05131f, 0.04820f, 0.04490f, 0.04167f, 0.03831f, 0.03498f, 0.03169f, 0.02850f, 0.02542f, 0.02249f, 0.01973f, 0.01714f, 0.01475f, 0.01256f, 0.01057f, 0.00878f, 0.00719f, 0.00579f, 0.00458f, 0.00355f, 0.00268f, 0.00196f, 0.00138f, 0.00092f, 0.00057f, 0.00032f, 0.00015f, 0.00004f,
    0.05664f, 0.05608f, 0.05463f, 0.05262f, 0.05019f, 0.04741f, 0.04439f, 0.04122f, 0.03809f, 0.03492f, 0.03175f, 0.02867f, 0.02569f, 0.02284f, 0.02014f, 0.01761f, 0.01525f, 0.01309f, 0.01111f, 0.00933f, 0.00773f, 0.00632f, 0.00509f, 0.00402f, 0.00311f, 0.00235f, 0.00172f, 0.00122f, 0.00082f, 0.00051f, 0.00029f, 0.00014f, 0.00004f,
    0.05319f, 0.05261f, 0.05115f, 0.04913f, 0.04671f, 0.04398f, 0.04104f, 0.03797f, 0.03493f, 0.03192f, 0.02891f, 0.02602f, 0.02323f, 0.02057f, 0.01808f, 0.01575f, 0.01360f, 0.01163f, 0.00985f, 0.00825f, 0.00682f, 0.00556f, 0.00447f, 0.00353f, 0.00273f, 0.00206f, 0.00151f, 0.00107f, 0.00072f, 0.00046f, 0.00026f, 0.00013f, 0.00004f,
    0.05017f, 0.04957f, 0.04808f, 0.04605f, 0.04364f, 0.04095f, 0.03807f, 0.03509f, 0.03214f, 0.02926f, 0.02641f, 0.02367f, 0.02104f, 0.01857f, 0.01626f, 0.01412f, 0.01215f, 0.01036f, 0.00874f, 0.00730f, 0.00602f, 0.00490f, 0.00393f, 0.00310f, 0.00240f, 0.00181f, 0.00133f, 0.00094f, 0.00064f, 0.00041f, 0.00023f, 0.00011f, 0.00004f,
    0.04752f, 0.04689f, 0.04539f, 0.04333f, 0.04092f, 0.03825f, 0.03543f, 0.03254f, 0.02966f, 0.02690f, 0.02419f, 0.02158f, 0.01912f, 0.01681f, 0.01466f, 0.01268f, 0.01088f, 0.00924f, 0.00778f, 0.00647f, 0.00533f, 0.00433f, 0.00346f, 0.00273f, 0.00211f, 0.00159f, 0.00117f, 0.00083f, 0.00056f, 0.00036f, 0.00021f, 0.00010f, 0.00003f,
};

/* Bilinear lookup of (E_ss, E_w5) at roughness r ∈ [0, 1], cosine mu ∈ [0, 1]. */
GB_FN void gb_ggx_albedo_row(float r, int *row, float *tr)
{
    float fr = gb_clampf(r, 0.0f, 1.0f) * 32.0f;
    *row = (int)gb_fminf(gb_floorf(fr), 31.0f);
    *tr = fr - (float)*row;
}
/* The same with the roughness row found once (gb_ggx_albedo_row). */
GB_FN void gb_ggx_albedo_at(int i, float tr, float mu, float *ess, float *ew5)
{
    float fx = gb_sqrtf(gb_clampf(mu, 0.0f, 1.0f)) * 32.0f;
    int k = (int)gb_fminf(gb_floorf(fx), 31.0f);
    float tx = fx - (float)k;
    int j = 33 * i + k;
    *ess = (1.0f - tr) * ((1.0f - tx) * gb_ggx_ess[j] + tx * gb_ggx_ess[j + 1]) +
           tr * ((1.0f - tx) * gb_ggx_ess[j + 33] + tx * gb_ggx_ess[j + 34]);
    *ew5 = (1.0f - tr) * ((1.0f - tx) * gb_ggx_ew5[j] + tx * gb_ggx_ew5[j + 1]) +
           tr * ((1.0f - tx) * gb_ggx_ew5[j + 33] + tx * gb_ggx_ew5[j + 34]);
}
GB_FN void gb_ggx_albedo(float r, float mu, float *ess, float *ew5)
{
    int i;
    float tr;
    gb_ggx_albedo_row(r, &i, &tr);
    gb_ggx_albedo_at(i, tr, mu, ess, ew5);
}
/* Cosine-weighted means ∫ E 2μ dμ of the interpolant, linear in r like the interpolant. */
GB_FN void gb_ggx_albedo_avg(float r, float *ess, float *ew5)
{
    float fr = gb_clampf(r, 0.0f, 1.0f) * 32.0f;
    int i = (int)gb_fminf(gb_floorf(fr), 31.0f);
    float tr = fr - (float)i;
    *ess = (1.0f - tr) * gb_ggx_ess_avg[i] + tr * gb_ggx_ess_avg[i + 1];
    *ew5 = (1.0f - tr) * gb_ggx_ew5_avg[i] + tr * gb_ggx_ew5_avg[i + 1];
}

/* Albedo of the dielectric specular layer at cosine mu, for the largest channel of F0 (as glTF's
 * max_value): exact F(μ) for a mirror, F0·(E_ss − E_w5) + E_w5 from the table otherwise. */
GB_FN float gb_bsdf_dielectric_spec_albedo(const gb_bsdf *b, float mu)
{
    float f0 = gb_vec3_max_comp(gb_bsdf_dielectric_f0(b)), ess, ew5;
    if (b->alpha < GB_ALPHA_DELTA)
        return gb_fresnel_schlick(f0, 1.0f, mu);
    gb_ggx_albedo(gb_sqrtf(b->alpha), mu, &ess, &ew5);
    return f0 * (ess - ew5) + ew5;
}

/* Diffuse coupling g(μ) = 1 − specular · E_spec(μ) and its cosine-weighted mean
 * G = ∫ g(μ) 2μ dμ (exact for a mirror: ∫ (1−μ)^5 2μ dμ = 1/21). See gb_bsdf_eval_upper(). */
GB_FN float gb_bsdf_diffuse_g(const gb_bsdf *b, float mu)
{
    return 1.0f - b->specular * gb_bsdf_dielectric_spec_albedo(b, mu);
}
GB_FN float gb_bsdf_diffuse_gmean(const gb_bsdf *b)
{
    float f0 = gb_vec3_max_comp(gb_bsdf_dielectric_f0(b)), ess, ew5;
    if (b->alpha < GB_ALPHA_DELTA)
        return 1.0f - b->specular * (f0 + (1.0f - f0) * (1.0f / 21.0f));
    gb_ggx_albedo_avg(gb_sqrtf(b->alpha), &ess, &ew5);
    return 1.0f - b->specular * (f0 * (ess - ew5) + ew5);
}

GB_FN int gb_bsdf_has_spec(const gb_bsdf *b)
{
    return gb_bsdf_w_metal(b) > 0.0f || (gb_bsdf_w_opaque(b) > 0.0f && b->specular > 0.0f);
}
GB_FN int gb_bsdf_has_diffuse(const gb_bsdf *b)
{
    return gb_bsdf_w_opaque(b) > 0.0f && gb_vec3_max_comp(b->base_color) > 0.0f;
}
GB_FN int gb_bsdf_spec_is_delta(const gb_bsdf *b) { return b->alpha < GB_ALPHA_DELTA; }

/* 1 when the material under the coat has a lobe at all. */
GB_FN int gb_bsdf_base_scatters(const gb_bsdf *b)
{
    return gb_bsdf_has_spec(b) || gb_bsdf_w_glass(b) > 0.0f || gb_bsdf_has_diffuse(b);
}

GB_FN int gb_bsdf_has_coat(const gb_bsdf *b) { return b->clearcoat > 0.0f; }
GB_FN int gb_bsdf_coat_is_delta(const gb_bsdf *b) { return b->clearcoat_alpha < GB_ALPHA_DELTA; }

GB_FN int gb_bsdf_is_delta(const gb_bsdf *b)
{
    int has_spec = gb_bsdf_has_spec(b), has_glass = gb_bsdf_w_glass(b) > 0.0f;
    if (gb_bsdf_has_coat(b)) {
        /* A mirror coat over nothing, over a mirror or over smooth glass. */
        if (!gb_bsdf_coat_is_delta(b))
            return 0;
        if (!gb_bsdf_base_scatters(b))
            return 1;
    }
    if (!has_spec && !has_glass)
        return 0; /* no lobe at all: a black, ordinary surface */
    return !gb_bsdf_has_diffuse(b) && (!has_spec || gb_bsdf_spec_is_delta(b));
}

GB_FN void gb_bsdf_add_coat(gb_bsdf *b, float clearcoat, float roughness)
{
    float c = gb_clampf(clearcoat, 0.0f, 1.0f), r = gb_clampf(roughness, 0.0f, 1.0f);
    if (!(c > 0.0f))
        return;
    b->clearcoat = c;
    b->clearcoat_alpha = r * r;
    b->flags &= ~GB_BSDF_LAMBERT;
}

/* F0 of the coat: ((1.5 − 1)/(1.5 + 1))², the extension's fixed IOR. */
#define GB_COAT_F0 0.04f

/* The coat's share c·F_c(μo) of the mix at |cos θo| = cos_o. */
GB_FN float gb_bsdf_coat_weight(const gb_bsdf *b, float cos_o)
{
    return b->clearcoat * gb_fresnel_schlick(GB_COAT_F0, 1.0f, gb_clampf(gb_fabsf(cos_o), 0.0f, 1.0f));
}

/* D_c·G2_c/(4 cos θo cos θi) of a rough coat, wo and wi in the upper hemisphere, h = their
 * half vector. */
GB_FN float gb_bsdf_coat_dg(const gb_bsdf *b, gb_vec3 h, gb_vec3 wo, gb_vec3 wi)
{
    return gb_ggx_d(h, b->clearcoat_alpha) * gb_ggx_g2(wo, wi, b->clearcoat_alpha) / (4.0f * wo.z * wi.z);
}

/* Probabilities of the three sampling lobes for |wo.z| = cos_o, proportional to an albedo
 * estimate of each: specular (GGX or mirror) by Schlick at cos_o, diffuse by its exact albedo
 * g(cos_o)·mean(baseColor) (floored so a present lobe is always reachable), smooth glass by its
 * weight. Written to p[0] (spec), p[1] (diffuse), p[2] (glass); all 0 when nothing scatters. */
GB_FN void gb_bsdf_lobe_probs(const gb_bsdf *b, float cos_o, float *p)
{
    float e_spec = 0.0f, e_diff = 0.0f, e_glass = 0.0f, sum;
    if (gb_bsdf_has_spec(b)) {
        float wsum = gb_bsdf_w_metal(b) + gb_bsdf_w_opaque(b) * b->specular;
        e_spec = gb_fmaxf(gb_bsdf_mean3(gb_bsdf_spec_color(b, cos_o)), GB_LOBE_MIN_ESTIMATE * wsum);
    }
    if (gb_bsdf_has_diffuse(b)) {
        e_diff = gb_bsdf_w_opaque(b) * gb_fmaxf(gb_bsdf_diffuse_g(b, cos_o), GB_LOBE_MIN_ESTIMATE) *
                 gb_fmaxf(gb_bsdf_mean3(b->base_color), GB_LOBE_MIN_ESTIMATE);
    }
    e_glass = gb_bsdf_w_glass(b);
    sum = e_spec + e_diff + e_glass;
    if (!(sum > 0.0f)) {
        p[0] = p[1] = p[2] = 0.0f;
        return;
    }
    p[0] = e_spec / sum;
    p[1] = e_diff / sum;
    p[2] = e_glass / sum;
}

/* gb_bsdf_albedo_hint() of the material under the coat. */
GB_FN gb_vec3 gb_bsdf_albedo_hint_base(const gb_bsdf *b, float cos_o)
{
    float c = gb_clampf(gb_fabsf(cos_o), 0.0f, 1.0f);
    gb_vec3 a = gb_bsdf_spec_color(b, c);
    if (gb_bsdf_has_diffuse(b))
        a = gb_vec3_madd(a, b->base_color, gb_bsdf_w_opaque(b) * gb_bsdf_diffuse_g(b, c));
    if (gb_bsdf_w_glass(b) > 0.0f) {
        float fr = gb_fresnel_dielectric(c, b->ior);
        a = gb_vec3_add(a, gb_vec3_scale(gb_vec3_madd(gb_v3s(fr), b->base_color, 1.0f - fr), gb_bsdf_w_glass(b)));
    }
    return a;
}

/* Probability that gb_bsdf_sample() draws from the coat at |cos θo| = cos_o (the rest goes to
 * the lobes under it, chosen by gb_bsdf_lobe_probs): the coat's weight c·F_c against the
 * albedo estimate of what it covers, (1 − c·F_c)·albedo hint (floored, so that a present base
 * stays reachable); 1 when nothing is under the coat. */
GB_FN float gb_bsdf_coat_prob(const gb_bsdf *b, float cos_o)
{
    float cw = gb_bsdf_coat_weight(b, cos_o), eb;
    if (!gb_bsdf_base_scatters(b))
        return 1.0f;
    eb = (1.0f - cw) * gb_fmaxf(gb_bsdf_mean3(gb_bsdf_albedo_hint_base(b, cos_o)), GB_LOBE_MIN_ESTIMATE);
    return cw / (cw + eb);
}

/* The coated f from the base's f_base for wo, wi in the upper hemisphere: (1 − cw)·f_base plus
 * cw times the rough coat's lobe (a mirror coat adds nothing here: it is a delta). */
GB_FN gb_vec3 gb_bsdf_coat_mix(const gb_bsdf *b, float cw, gb_vec3 f_base, gb_vec3 h, gb_vec3 wo, gb_vec3 wi)
{
    gb_vec3 f = gb_vec3_scale(f_base, 1.0f - cw);
    if (!gb_bsdf_coat_is_delta(b))
        f = gb_vec3_add(f, gb_v3s(cw * gb_bsdf_coat_dg(b, h, wo, wi)));
    return f;
}

/* The coated pdf from the base's non-delta pdf_base (its lobe choice included), upper
 * hemisphere: the coat is chosen with gb_bsdf_coat_prob. */
GB_FN float gb_bsdf_coat_pdf(const gb_bsdf *b, float pdf_base, gb_vec3 wo, gb_vec3 wi)
{
    float pc = gb_bsdf_coat_prob(b, wo.z);
    float pdf = (1.0f - pc) * pdf_base;
    if (!gb_bsdf_coat_is_delta(b))
        pdf += pc * gb_ggx_vndf_reflect_pdf(wo, wi, b->clearcoat_alpha);
    return pdf;
}

/* f of the non-delta lobes for wo, wi both in the upper hemisphere (z ≥ GB_COS_EPS).
 *
 * The diffuse term. glTF's fresnel_mix weights the diffuse by (1 − specular·max F(v·h)), with
 * the half vector of the diffuse pair; that gains energy wherever the specular layer reflects
 * more than the diffuse loses: measured directional albedo of a white smooth dielectric (F0 0.04)
 * is 1.03 at 60°, 1.35 at 80° and 1.84 at 89° (see test_bsdf_energy_table with
 * GB_BSDF_GLTF_LITERAL_MIX). By default we use the reciprocal, energy-conserving coupling of
 * Kelemen & Szirmay-Kalos (2001) / Kulla & Conty (2017) instead:
 *     f_d = baseColor/π · g(μo) g(μi) / G,   g(μ) = 1 − specular·E_spec(μ),  G = ∫ g 2μ dμ,
 * with E_spec the directional albedo of the Fresnel-weighted GGX layer (largest F0 channel).
 * Its albedo is exactly g(μo), so white diffuse + specular layer sums to 1 up to the table error
 * (and exactly for a mirror layer); specular = 0 gives pure Lambert exactly; at normal incidence
 * the diffuse albedo is ≈ 1 − F0, like glTF's. Define GB_BSDF_GLTF_LITERAL_MIX to get the
 * literal glTF formula. */
GB_FN gb_vec3 gb_bsdf_eval_upper(const gb_bsdf *b, gb_vec3 wo, gb_vec3 wi)
{
    gb_vec3 h = gb_vec3_normalize(gb_vec3_add(wo, wi));
    float voh = gb_clampf(gb_vec3_dot(wo, h), 0.0f, 1.0f);
    gb_vec3 f = gb_v3s(0.0f);
    if (gb_bsdf_has_diffuse(b)) {
#ifdef GB_BSDF_GLTF_LITERAL_MIX
        gb_vec3 fr = gb_fresnel_schlick3(gb_bsdf_dielectric_f0(b), 1.0f, voh);
        float kd = gb_bsdf_w_opaque(b) * (1.0f - b->specular * gb_vec3_max_comp(fr)) * GB_INV_PI;
#else
        float gm = gb_bsdf_diffuse_gmean(b);
        float kd = gm > 0.0f ? gb_bsdf_w_opaque(b) * gb_bsdf_diffuse_g(b, wo.z) * gb_bsdf_diffuse_g(b, wi.z) /
                                   gm * GB_INV_PI
                             : 0.0f;
#endif
        f = gb_vec3_scale(b->base_color, kd);
    }
    if (gb_bsdf_has_spec(b) && !gb_bsdf_spec_is_delta(b)) {
        float dg = gb_ggx_d(h, b->alpha) * gb_ggx_g2(wo, wi, b->alpha) / (4.0f * wo.z * wi.z);
        f = gb_vec3_madd(f, gb_bsdf_spec_color(b, voh), dg);
    }
    return f;
}

/* Mixture pdf of the non-delta lobes, wo and wi in the upper hemisphere, given lobe probs p. */
GB_FN float gb_bsdf_pdf_upper(const gb_bsdf *b, const float *p, gb_vec3 wo, gb_vec3 wi)
{
    float pdf = p[1] * gb_cosine_hemisphere_pdf(wi.z);
    if (p[0] > 0.0f && !gb_bsdf_spec_is_delta(b))
        pdf += p[0] * gb_ggx_vndf_reflect_pdf(wo, wi, b->alpha);
    return pdf;
}

GB_FN gb_vec3 gb_bsdf_eval(const gb_bsdf *b, gb_vec3 wo, gb_vec3 wi)
{
    float side = wo.z < 0.0f ? -1.0f : 1.0f;
    if (!(gb_fabsf(wo.z) >= GB_COS_EPS) || !(wo.z * wi.z > 0.0f) || !(gb_fabsf(wi.z) >= GB_COS_EPS))
        return gb_v3s(0.0f);
    if (b->flags & GB_BSDF_LAMBERT)
        return gb_vec3_scale(b->base_color, GB_INV_PI);
    /* Two-sided: mirror the frame so that wo is on the +z side. */
    wo.z *= side;
    wi.z *= side;
    if (gb_bsdf_has_coat(b))
        return gb_bsdf_coat_mix(b, gb_bsdf_coat_weight(b, wo.z), gb_bsdf_eval_upper(b, wo, wi),
                                gb_vec3_normalize(gb_vec3_add(wo, wi)), wo, wi);
    return gb_bsdf_eval_upper(b, wo, wi);
}

GB_FN gb_bsdf_wo gb_bsdf_wo_make(const gb_bsdf *b, gb_vec3 wo)
{
    gb_bsdf_wo c;
    c.wo_z = wo.z;
    c.side = wo.z < 0.0f ? -1.0f : 1.0f;
    c.ok = gb_fabsf(wo.z) >= GB_COS_EPS;
    wo.z *= c.side;
    c.wo = wo;
    c.f0 = gb_bsdf_dielectric_f0(b);
    c.f0max = gb_vec3_max_comp(c.f0);
    c.kd_o = c.gmean = c.g2_o = c.tr = c.coat_w = c.g2c_o = 0.0f;
    c.row = 0;
    if (b->flags & GB_BSDF_LAMBERT)
        return c;
    if (gb_bsdf_has_coat(b)) {
        c.coat_w = gb_bsdf_coat_weight(b, wo.z);
        if (!gb_bsdf_coat_is_delta(b))
            c.g2c_o = 1.0f + gb_ggx_lambda(wo, b->clearcoat_alpha);
    }
    gb_ggx_albedo_row(gb_sqrtf(b->alpha), &c.row, &c.tr);
    if (gb_bsdf_has_diffuse(b)) {
        c.gmean = gb_bsdf_diffuse_gmean(b);
        c.kd_o = gb_bsdf_w_opaque(b) * gb_bsdf_diffuse_g(b, wo.z);
    }
    if (gb_bsdf_has_spec(b) && !gb_bsdf_spec_is_delta(b))
        c.g2_o = 1.0f + gb_ggx_lambda(wo, b->alpha);
    return c;
}

GB_FN gb_vec3 gb_bsdf_eval_wo_lobes(const gb_bsdf *b, const gb_bsdf_wo *c, gb_vec3 wi, int diffuse)
{
    if (!c->ok || !(c->wo_z * wi.z > 0.0f) || !(gb_fabsf(wi.z) >= GB_COS_EPS))
        return gb_v3s(0.0f);
    if (b->flags & GB_BSDF_LAMBERT)
        return diffuse ? gb_vec3_scale(b->base_color, GB_INV_PI) : gb_v3s(0.0f);
    wi.z *= c->side;
    /* gb_bsdf_eval_upper() with the wo factors of c. */
    gb_vec3 wo = c->wo;
    gb_vec3 h = gb_vec3_normalize(gb_vec3_add(wo, wi));
    float voh = gb_clampf(gb_vec3_dot(wo, h), 0.0f, 1.0f);
    gb_vec3 f = gb_v3s(0.0f);
    if (diffuse && gb_bsdf_has_diffuse(b)) {
#ifdef GB_BSDF_GLTF_LITERAL_MIX
        gb_vec3 fr = gb_fresnel_schlick3(c->f0, 1.0f, voh);
        float kd = gb_bsdf_w_opaque(b) * (1.0f - b->specular * gb_vec3_max_comp(fr)) * GB_INV_PI;
#else
        float kd = 0.0f;
        if (c->gmean > 0.0f) {
            float gi;
            if (b->alpha < GB_ALPHA_DELTA) {
                gi = 1.0f - b->specular * gb_fresnel_schlick(c->f0max, 1.0f, wi.z);
            } else {
                float ess, ew5;
                gb_ggx_albedo_at(c->row, c->tr, wi.z, &ess, &ew5);
                gi = 1.0f - b->specular * (c->f0max * (ess - ew5) + ew5);
            }
            kd = c->kd_o * gi / c->gmean * GB_INV_PI;
        }
#endif
        f = gb_vec3_scale(b->base_color, kd);
    }
    if (gb_bsdf_has_spec(b) && !gb_bsdf_spec_is_delta(b)) {
        float dg = gb_ggx_d(h, b->alpha) * (1.0f / (c->g2_o + gb_ggx_lambda(wi, b->alpha))) / (4.0f * wo.z * wi.z);
        gb_vec3 fm = gb_fresnel_schlick3(b->base_color, 1.0f, voh);
        gb_vec3 fd = gb_fresnel_schlick3(c->f0, 1.0f, voh);
        gb_vec3 sc = gb_vec3_add(gb_vec3_scale(fm, gb_bsdf_w_metal(b)),
                                 gb_vec3_scale(fd, gb_bsdf_w_opaque(b) * b->specular));
        f = gb_vec3_madd(f, sc, dg);
    }
    if (gb_bsdf_has_coat(b)) {
        /* gb_bsdf_coat_mix() with the wo factors of c. */
        f = gb_vec3_scale(f, 1.0f - c->coat_w);
        if (!gb_bsdf_coat_is_delta(b)) {
            float ac = b->clearcoat_alpha;
            float dg = gb_ggx_d(h, ac) * (1.0f / (c->g2c_o + gb_ggx_lambda(wi, ac))) / (4.0f * wo.z * wi.z);
            f = gb_vec3_add(f, gb_v3s(c->coat_w * dg));
        }
    }
    return f;
}

GB_FN gb_vec3 gb_bsdf_eval_wo(const gb_bsdf *b, const gb_bsdf_wo *c, gb_vec3 wi)
{
    return gb_bsdf_eval_wo_lobes(b, c, wi, 1);
}

GB_FN float gb_bsdf_pdf(const gb_bsdf *b, gb_vec3 wo, gb_vec3 wi)
{
    float p[3];
    float side = wo.z < 0.0f ? -1.0f : 1.0f;
    if (!(gb_fabsf(wo.z) >= GB_COS_EPS) || !(wo.z * wi.z > 0.0f) || !(gb_fabsf(wi.z) >= GB_COS_EPS))
        return 0.0f;
    if (b->flags & GB_BSDF_LAMBERT)
        return gb_fabsf(wi.z) * GB_INV_PI;
    wo.z *= side;
    wi.z *= side;
    gb_bsdf_lobe_probs(b, wo.z, p);
    if (gb_bsdf_has_coat(b))
        return gb_bsdf_coat_pdf(b, gb_bsdf_pdf_upper(b, p, wo, wi), wo, wi);
    return gb_bsdf_pdf_upper(b, p, wo, wi);
}

/* gb_bsdf_sample() of the material under the coat (all of it without a coat), not pure Lambert
 * (gb_bsdf_sample samples that itself), wo valid. */
GB_FN int gb_bsdf_sample_base(const gb_bsdf *b, gb_vec3 wo, float u0, float u1, float u2, gb_bsdf_sampled *s)
{
    float p[3];
    float side = wo.z < 0.0f ? -1.0f : 1.0f;
    gb_vec3 wo_l, wi_l, f;
    float pdf;
    wo_l = gb_v3(wo.x, wo.y, wo.z * side);
    gb_bsdf_lobe_probs(b, wo_l.z, p);
    u0 = gb_clampf(u0, 0.0f, 0.99999994f);

    if (u0 >= p[0] + p[1]) {
        /* Smooth glass: exact Fresnel, reflect with F and transmit with (1 − F)·baseColor
         * (KHR_materials_transmission tints transmission by baseColor). The remapped u0 picks
         * the branch. No 1/η² radiance scaling: see the header comment. */
        float w = gb_bsdf_w_glass(b);
        float uu = p[2] > 0.0f ? gb_clampf((u0 - p[0] - p[1]) / p[2], 0.0f, 1.0f) : 0.0f;
        float fr, tr, pr;
        int volume = (b->flags & GB_MAT_VOLUME) != 0u;
        gb_vec3 wt = gb_v3(-wo.x, -wo.y, -wo.z);
        if (!(p[2] > 0.0f))
            return 0;
        if (volume) {
            /* wo.z > 0 is outside (η = ior), wo.z < 0 inside (η = 1/ior; TIR possible). */
            float eta = wo.z > 0.0f ? b->ior : 1.0f / b->ior;
            fr = gb_fresnel_dielectric(wo.z, b->ior);
            if (fr < 1.0f && !gb_refract(wo, gb_v3(0.0f, 0.0f, side), eta, &wt))
                fr = 1.0f;
        } else {
            fr = gb_fresnel_dielectric(gb_fabsf(wo.z), b->ior);
        }
        tr = (1.0f - fr) * gb_bsdf_mean3(b->base_color);
        pr = fr + tr > 0.0f ? fr / (fr + tr) : 1.0f;
        if (uu < pr || !(tr > 0.0f)) {
            if (!(fr > 0.0f))
                return 0;
            s->wi = gb_v3(-wo.x, -wo.y, wo.z);
            s->pdf = p[2] * pr;
            s->weight = gb_v3s(w * fr / s->pdf);
            s->flags = GB_SAMPLE_DELTA;
        } else {
            s->wi = wt;
            s->pdf = p[2] * (1.0f - pr);
            s->weight = gb_vec3_scale(b->base_color, w * (1.0f - fr) / s->pdf);
            s->flags = GB_SAMPLE_DELTA | GB_SAMPLE_TRANSMIT;
        }
        return s->pdf > 0.0f && gb_vec3_is_finite(s->weight) && gb_vec3_is_finite(s->wi);
    }

    if (u0 < p[0]) {
        if (gb_bsdf_spec_is_delta(b)) {
            /* Smooth mirror: f = F(cos θo) δ / cos, so the weight is F / (choice probability). */
            s->wi = gb_v3(-wo.x, -wo.y, wo.z);
            s->pdf = p[0];
            s->weight = gb_vec3_scale(gb_bsdf_spec_color(b, wo_l.z), 1.0f / p[0]);
            s->flags = GB_SAMPLE_DELTA;
            return gb_vec3_is_finite(s->weight);
        }
        wi_l = gb_reflect(wo_l, gb_ggx_sample_vndf(wo_l, b->alpha, u1, u2));
    } else {
        wi_l = gb_sample_cosine_hemisphere(u1, u2);
    }
    /* A non-delta sample: weight = f·|cos|/pdf with the mixture pdf of all non-delta lobes
     * (one-sample MIS across lobes), exactly what gb_bsdf_eval()/gb_bsdf_pdf() return. */
    if (!(wi_l.z >= GB_COS_EPS))
        return 0; /* reflected below the surface (GGX multiple-scattering loss) or on the rim */
    pdf = gb_bsdf_pdf_upper(b, p, wo_l, wi_l);
    if (!(pdf > 0.0f))
        return 0;
    f = gb_bsdf_eval_upper(b, wo_l, wi_l);
    s->wi = gb_v3(wi_l.x, wi_l.y, wi_l.z * side);
    s->pdf = pdf;
    s->weight = gb_vec3_scale(f, wi_l.z / pdf);
    s->flags = 0u;
    return gb_vec3_is_finite(s->weight) && gb_isfinite(pdf);
}

GB_FN int gb_bsdf_sample(const gb_bsdf *b, gb_vec3 wo, float u0, float u1, float u2, gb_bsdf_sampled *s)
{
    float side = wo.z < 0.0f ? -1.0f : 1.0f, cw = 0.0f, pc = 0.0f, pdf, p[3];
    gb_vec3 wo_l = gb_v3(wo.x, wo.y, wo.z * side), wi_l, h, f;
    int coat = gb_bsdf_has_coat(b);
    if (!(gb_fabsf(wo.z) >= GB_COS_EPS) || !gb_vec3_is_finite(wo))
        return 0;
    if (b->flags & GB_BSDF_LAMBERT) {
        /* Pure Lambert (never coated) samples here, not through a call. */
        wi_l = gb_sample_cosine_hemisphere(u1, u2);
        if (!(wi_l.z >= GB_COS_EPS) || !(gb_vec3_max_comp(b->base_color) > 0.0f))
            return 0; /* on the rim, or black: nothing scatters */
        s->wi = gb_v3(wi_l.x, wi_l.y, wi_l.z * side);
        s->pdf = wi_l.z * GB_INV_PI;
        s->weight = b->base_color; /* (base/π)·cos / (cos/π) */
        s->flags = 0u;
        return 1;
    }
    if (coat) {
        cw = gb_bsdf_coat_weight(b, wo_l.z);
        pc = gb_bsdf_coat_prob(b, wo_l.z);
        u0 = gb_clampf(u0, 0.0f, 0.99999994f);
    }
    if (coat && u0 < pc) {
        if (gb_bsdf_coat_is_delta(b)) {
            /* Mirror coat: f = c·F_c(μo) δ / cos, so the weight is c·F_c / (choice probability). */
            s->wi = gb_v3(-wo.x, -wo.y, wo.z);
            s->pdf = pc;
            s->weight = gb_v3s(cw / pc);
            s->flags = GB_SAMPLE_DELTA;
            return gb_vec3_is_finite(s->weight);
        }
        wi_l = gb_reflect(wo_l, gb_ggx_sample_vndf(wo_l, b->clearcoat_alpha, u1, u2));
    } else {
        /* The lobes under the coat (all of them without one), u0 remapped to [0, 1) for their
         * own choice. One call site, so that an uncoated BSDF samples as it did before coats. */
        if (!gb_bsdf_sample_base(b, wo, coat ? (u0 - pc) / (1.0f - pc) : u0, u1, u2, s))
            return 0;
        if (!coat)
            return 1;
        if (s->flags & GB_SAMPLE_DELTA) {
            s->pdf *= 1.0f - pc;
            s->weight = gb_vec3_scale(s->weight, (1.0f - cw) / (1.0f - pc));
            return s->pdf > 0.0f && gb_vec3_is_finite(s->weight);
        }
        wi_l = gb_v3(s->wi.x, s->wi.y, s->wi.z * side);
    }
    /* A non-delta sample: one-sample MIS over the coat and every non-delta lobe under it, as
     * gb_bsdf_eval()/gb_bsdf_pdf() compute them. */
    if (!(wi_l.z >= GB_COS_EPS))
        return 0;
    gb_bsdf_lobe_probs(b, wo_l.z, p);
    pdf = gb_bsdf_coat_pdf(b, gb_bsdf_pdf_upper(b, p, wo_l, wi_l), wo_l, wi_l);
    if (!(pdf > 0.0f))
        return 0;
    h = gb_vec3_normalize(gb_vec3_add(wo_l, wi_l));
    f = gb_bsdf_coat_mix(b, cw, gb_bsdf_eval_upper(b, wo_l, wi_l), h, wo_l, wi_l);
    s->wi = gb_v3(wi_l.x, wi_l.y, wi_l.z * side);
    s->pdf = pdf;
    s->weight = gb_vec3_scale(f, wi_l.z / pdf);
    s->flags = 0u;
    return gb_vec3_is_finite(s->weight) && gb_isfinite(pdf);
}

GB_FN gb_vec3 gb_bsdf_albedo_hint(const gb_bsdf *b, float cos_o)
{
    gb_vec3 a = gb_bsdf_albedo_hint_base(b, cos_o);
    if (gb_bsdf_has_coat(b)) {
        float cw = gb_bsdf_coat_weight(b, cos_o);
        a = gb_vec3_add(gb_vec3_scale(a, 1.0f - cw), gb_v3s(cw));
    }
    return a;
}

GB_FN float gb_bsdf_pdf_defensive(const gb_bsdf *b, gb_vec3 wo, gb_vec3 wi)
{
    float pc = wo.z * wi.z > 0.0f && gb_fabsf(wi.z) >= GB_COS_EPS ? gb_fabsf(wi.z) * GB_INV_PI : 0.0f;
    return 0.5f * pc + 0.5f * gb_bsdf_pdf(b, wo, wi);
}

GB_FN int gb_bsdf_sample_defensive(const gb_bsdf *b, gb_vec3 wo, float u0, float u1, float u2, gb_bsdf_sampled *s)
{
    gb_vec3 wi, f;
    float pdf;
    if (!(gb_fabsf(wo.z) >= GB_COS_EPS) || !gb_vec3_is_finite(wo))
        return 0;
    if (u0 >= 0.5f) {
        if (!gb_bsdf_sample(b, wo, 2.0f * u0 - 1.0f, u1, u2, s))
            return 0;
        if (s->flags & GB_SAMPLE_DELTA) {
            s->pdf *= 0.5f;
            s->weight = gb_vec3_scale(s->weight, 2.0f);
            return 1;
        }
        wi = s->wi;
    } else {
        wi = gb_sample_cosine_hemisphere(u1, u2);
        if (wo.z < 0.0f)
            wi.z = -wi.z;
    }
    pdf = gb_bsdf_pdf_defensive(b, wo, wi);
    if (!(pdf > 0.0f))
        return 0;
    f = gb_bsdf_eval(b, wo, wi);
    s->wi = wi;
    s->pdf = pdf;
    s->weight = gb_vec3_scale(f, gb_fabsf(wi.z) / pdf);
    s->flags = 0u;
    return gb_vec3_is_finite(s->weight);
}

#endif
