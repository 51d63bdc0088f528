/* SPDX-License-Identifier: MIT */
#include "common/bsdf.h"

/* Evaluates the shared BSDF and sampling code on the device, so the OpenCL compiler sees every
 * function of common/bsdf.h and common/sampling.h and tests can compare with the host.
 * Reads:  params[16·i + k]: base_color rgb (0–2), metallic (3), roughness (4), specular_color
 *         rgb (5–7), specular (8), transmission (9), ior (10), flags as float (11), u0 u1 u2
 *         (12–14), clearcoat factor (15; its roughness is the factor squared); dirs[6·i + k]: wo
 *         (0–2), wi (3–5).
 * Writes: out[16·i + k]: eval rgb (0–2), pdf (3), is_delta (4), sample ok (5), sampled wi
 *         (6–8), weight rgb (9–11), sample pdf (12), sample flags (13), octahedral round trip
 *         of wo: dot(decode(encode(wo)), wo) (14), defensive pdf of wi (15); out2[4·i + k]:
 *         defensive sample ok × its pdf (0), its weight's mean (1), albedo hint mean at wo.z (2),
 *         0 (3).
 * Invariant: one work-item per input, no shared state. */
__kernel void gb_bsdf_probe(const __global float *params, const __global float *dirs, __global float *out,
                            __global float *out2, gb_u32 count)
{
    gb_u32 i = (gb_u32)get_global_id(0);
    const __global float *p;
    gb_bsdf b;
    gb_bsdf_sampled s;
    gb_vec3 wo, wi, f;
    int ok;
    if (i >= count)
        return;
    p = params + 16u * i;
    b = gb_bsdf_make(gb_v3(p[0], p[1], p[2]), p[3], p[4], gb_v3(p[5], p[6], p[7]), p[8], p[9], p[10],
                     (gb_u32)p[11]);
    gb_bsdf_add_coat(&b, p[15], p[15] * p[15]);
    wo = gb_vec3_load(dirs, 2u * i);
    wi = gb_vec3_load(dirs, 2u * i + 1u);
    f = gb_bsdf_eval(&b, wo, wi);
    out[16u * i + 0u] = f.x;
    out[16u * i + 1u] = f.y;
    out[16u * i + 2u] = f.z;
    out[16u * i + 3u] = gb_bsdf_pdf(&b, wo, wi);
    out[16u * i + 4u] = (float)gb_bsdf_is_delta(&b);
    ok = gb_bsdf_sample(&b, wo, p[12], p[13], p[14], &s);
    out[16u * i + 5u] = (float)ok;
    if (!ok) {
        s.wi = gb_v3s(0.0f);
        s.weight = gb_v3s(0.0f);
        s.pdf = 0.0f;
        s.flags = 0u;
    }
    out[16u * i + 6u] = s.wi.x;
    out[16u * i + 7u] = s.wi.y;
    out[16u * i + 8u] = s.wi.z;
    out[16u * i + 9u] = s.weight.x;
    out[16u * i + 10u] = s.weight.y;
    out[16u * i + 11u] = s.weight.z;
    out[16u * i + 12u] = s.pdf;
    out[16u * i + 13u] = (float)s.flags;
    out[16u * i + 14u] = gb_vec3_dot(gb_oct_decode(gb_oct_encode(wo)), wo);
    out[16u * i + 15u] = gb_bsdf_pdf_defensive(&b, wo, wi);
    ok = gb_bsdf_sample_defensive(&b, wo, p[12], p[13], p[14], &s);
    out2[4u * i + 0u] = ok ? s.pdf : 0.0f;
    out2[4u * i + 1u] = ok ? gb_bsdf_mean3(s.weight) : 0.0f;
    out2[4u * i + 2u] = gb_bsdf_mean3(gb_bsdf_albedo_hint(&b, wo.z));
    out2[4u * i + 3u] = 0.0f;
}

/* Exercises the remaining samplers so that the compiler checks them too.
 * Reads:  u[2·i + k]: two uniform numbers.
 * Writes: out[16·i + k]: cosine-hemisphere direction (0–2) and its pdf (3), triangle
 *         barycentrics (4–6), GGX VNDF pdf of the normal sampled for wo = (0.6, 0, 0.8), α = 0.3
 *         (7), uniform sphere z (8), hemisphere z (9), cone z for cos_max 0.9 (10), cone pdf (11),
 *         exact Fresnel at cos = u0 for η = 1.5 (12), Schlick with F0 0.04 (13), power and
 *         balance heuristics of (u0, u1) (14, 15).
 * Invariant: one work-item per input, no shared state. */
__kernel void gb_sampling_probe(const __global float *u, __global float *out, gb_u32 count)
{
    gb_u32 i = (gb_u32)get_global_id(0);
    gb_vec3 d, t, m, wo;
    float u0, u1;
    if (i >= count)
        return;
    u0 = u[2u * i];
    u1 = u[2u * i + 1u];
    d = gb_sample_cosine_hemisphere(u0, u1);
    t = gb_sample_triangle(u0, u1);
    wo = gb_v3(0.6f, 0.0f, 0.8f);
    m = gb_ggx_sample_vndf(wo, 0.3f, u0, u1);
    out[16u * i + 0u] = d.x;
    out[16u * i + 1u] = d.y;
    out[16u * i + 2u] = d.z;
    out[16u * i + 3u] = gb_cosine_hemisphere_pdf(d.z);
    out[16u * i + 4u] = t.x;
    out[16u * i + 5u] = t.y;
    out[16u * i + 6u] = t.z;
    out[16u * i + 7u] = gb_ggx_vndf_pdf(wo, m, 0.3f);
    out[16u * i + 8u] = gb_sample_uniform_sphere(u0, u1).z * gb_uniform_sphere_pdf();
    out[16u * i + 9u] = gb_sample_uniform_hemisphere(u0, u1).z * gb_uniform_hemisphere_pdf();
    out[16u * i + 10u] = gb_sample_uniform_cone(u0, u1, 0.9f).z;
    out[16u * i + 11u] = gb_uniform_cone_pdf(0.9f);
    out[16u * i + 12u] = gb_fresnel_dielectric(u0, 1.5f);
    out[16u * i + 13u] = gb_fresnel_schlick(0.04f, 1.0f, u0);
    out[16u * i + 14u] = gb_mis_power(u0, u1);
    out[16u * i + 15u] = gb_mis_balance(u0, u1);
}
