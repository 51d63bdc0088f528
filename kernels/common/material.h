/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_MATERIAL_H
#define GB_COMMON_MATERIAL_H

#include "common/compat.h"

/* Material flags (gb_material.flags). */
#define GB_MAT_DOUBLE_SIDED 1u /* emission leaves both faces (DESIGN §2) */
#define GB_MAT_VOLUME 2u       /* KHR_materials_volume present: a solid that refracts; else thin-walled */

/* glTF alphaMode (gb_material.alpha_mode). OPAQUE ignores alpha; MASK makes every point whose
 * alpha (baseColorFactor.a × baseColorTexture.a × COLOR_0.a) is below alphaCutoff a hole for
 * every ray; BLEND lets a ray through with probability 1 − alpha (stochastic transparency).
 * Rays meet them in host/trace/tracer.c (Embree filter functions); kernels never read these. */
#define GB_ALPHA_OPAQUE 0u
#define GB_ALPHA_MASK 1u
#define GB_ALPHA_BLEND 2u

/* A glTF material after the loader has resolved factors and extensions (DESIGN §2). Scalars in
 * explicit 16-byte rows: the struct is shared with kernels (no float3, no bool, no size_t).
 * Texture fields are indices into gb_scene.textures, or -1 when absent; the UV set and
 * KHR_texture_transform of each are in gb_scene.tex_maps (host only). emissive already
 * includes KHR_materials_emissive_strength. */
typedef struct gb_material {
    float base_color[3];     /* row 0: baseColorFactor rgb (linear) */
    float metallic;
    float emissive[3];       /* row 1: emissiveFactor × emissiveStrength */
    float roughness;         /* perceptual roughness; GGX α = roughness² */
    float specular_color[3]; /* row 2: KHR_materials_specular specularColorFactor (default 1) */
    float specular;          /*        specularFactor (default 1; 0 gives pure Lambert) */
    float transmission;      /* row 3: KHR_materials_transmission transmissionFactor */
    float ior;               /*        KHR_materials_ior (default 1.5) */
    gb_u32 flags;            /*        GB_MAT_* */
    gb_i32 base_color_tex;   /*        sRGB decoded to linear by the loader; alpha: see alpha_mode */
    gb_i32 metal_rough_tex;  /* row 4: G = roughness, B = metallic (glTF) */
    gb_i32 emissive_tex;     /*        sRGB decoded to linear */
    gb_i32 normal_tex;       /*        tangent-space normal map (linear) */
    float normal_scale;
    float base_alpha;        /* row 5: baseColorFactor alpha */
    float alpha_cutoff;      /*        alphaCutoff (default 0.5), read in MASK mode */
    gb_u32 alpha_mode;       /*        GB_ALPHA_* */
    float clearcoat;         /*        KHR_materials_clearcoat clearcoatFactor (0: no coat) */
    float clearcoat_roughness; /* row 6: clearcoatRoughnessFactor (perceptual; α = r²) */
    gb_i32 clearcoat_tex;      /*        R multiplies clearcoatFactor (linear) */
    gb_i32 clearcoat_rough_tex; /*       G multiplies clearcoatRoughnessFactor (linear) */
    gb_u32 pad0;
} gb_material; /* 112 bytes; checked in tests */

#endif
