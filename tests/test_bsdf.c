/* SPDX-License-Identifier: MIT */
/* Tests of kernels/common/bsdf.h (the glTF metallic-roughness BSDF of DESIGN §2): the value
 * against the glTF reference formulas, white furnace and energy ≤ 1 for every lobe over
 * roughness × angle, smooth glass (R + T = 1, normal-incidence reflectance, TIR, Snell), chi² of
 * gb_bsdf_sample() against gb_bsdf_pdf(), reciprocity, sample/eval/pdf consistency,
 * degenerate inputs, and the KHR_materials_clearcoat layer (its value against the extension's
 * formula, furnace, chi², consistency, delta classification). */
#define GB_CHI2_ONLY
#include "test_sampling.c" /* the chi² machinery (gb_chi2_run) */
#undef GB_CHI2_ONLY

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>

#include <CL/cl.h>

#include "common/bsdf.h"
#include "gbgi/bins.h"
#include "gbgi/lobes.h"
#include "gbgi/records.h"

#ifdef GB_TEST_SANITIZE
/* ASan+UBSan runs ~3x slower: fewer samples, same properties. */
#define CHI2_SAMPLES 250000
#define FURNACE_SAMPLES 30000
#else
#define CHI2_SAMPLES 1000000
#define FURNACE_SAMPLES 50000
#endif

/* Number of chi² tests in this binary, for the Šidák correction (see test_bsdf_chi2). */
#define NUM_CHI2 20

static gb_bsdf make(float r, float g, float b, float metallic, float roughness, float specular, float transmission,
                    float ior, gb_u32 flags)
{
    return gb_bsdf_make(gb_v3(r, g, b), metallic, roughness, gb_v3s(1.0f), specular, transmission, ior, flags);
}

static gb_vec3 dir_deg(float theta_deg, float phi_deg)
{
    float t = theta_deg * GB_PI / 180.0f, p = phi_deg * GB_PI / 180.0f;
    return gb_v3(sinf(t) * cosf(p), sinf(t) * sinf(p), cosf(t));
}

static double rel_err(double a, double b) { return fabs(a - b) / fmax(fmax(fabs(a), fabs(b)), 1e-30); }

/* Mean and standard error of the sample weight (channel mean) over n samples: the directional
 * albedo ∫ f |cos| dωi, delta lobes included. */
static void albedo_sampled(const gb_bsdf *b, gb_vec3 wo, int n, gb_u64 seed, double *mean, double *se)
{
    gb_rng rng = gb_rng_init(seed, 1, 2);
    double s = 0.0, s2 = 0.0;
    for (int i = 0; i < n; ++i) {
        gb_bsdf_sampled bs;
        float u0 = gb_rng_float(&rng), u1 = gb_rng_float(&rng), u2 = gb_rng_float(&rng);
        if (!gb_bsdf_sample(b, wo, u0, u1, u2, &bs))
            continue;
        double w = ((double)bs.weight.x + bs.weight.y + bs.weight.z) / 3.0;
        s += w;
        s2 += w * w;
    }
    *mean = s / n;
    *se = sqrt(fmax(s2 / n - *mean * *mean, 0.0) / n);
}

/* ---------------------------------------------------------------------------------------------
 * The value: glTF 2.0 Appendix B and KHR_materials_specular, written out independently in double
 * in the spec's own form (V = G2 / (4 |n·l| |n·v|) of the Sample Viewer, D in the textbook
 * form); the diffuse term is the energy-conserving coupling of bsdf.h (glTF's literal one with
 * GB_BSDF_GLTF_LITERAL_MIX). Float evaluation of the same terms agrees to ~1e-6 relative; 1e-4 leaves room for the
 * different but equivalent formulas (Λ form vs V form) at grazing angles. */
static double gltf_reference(double base, double metallic, double roughness, double spec_color, double specular,
                             double ior, gb_vec3 v, gb_vec3 l)
{
    double a = roughness * roughness, a2 = a * a;
    double hx = v.x + l.x, hy = v.y + l.y, hz = v.z + l.z, hl = sqrt(hx * hx + hy * hy + hz * hz);
    hx /= hl, hy /= hl, hz /= hl;
    double nv = v.z, nl = l.z, nh = hz, vh = fabs(v.x * hx + v.y * hy + v.z * hz);
    double d = a2 / (M_PI * pow(nh * nh * (a2 - 1.0) + 1.0, 2.0));
    double vis = 0.5 / (nl * sqrt(nv * nv * (1.0 - a2) + a2) + nv * sqrt(nl * nl * (1.0 - a2) + a2));
    double w5 = pow(1.0 - vh, 5.0);
    double f_metal = base + (1.0 - base) * w5;
    double f0 = fmin(pow((ior - 1.0) / (ior + 1.0), 2.0) * spec_color, 1.0);
    double fr = f0 + (1.0 - f0) * w5;
#ifdef GB_BSDF_GLTF_LITERAL_MIX
    double diffuse = (1.0 - specular * fr) * base / M_PI;
#else
    /* The energy-conserving coupling documented in bsdf.h, g(μo) g(μi) / G, from the header's
     * own g and G (their values are checked by test_bsdf_albedo_table). */
    gb_bsdf bb = gb_bsdf_make(gb_v3s((float)base), 0.0f, (float)roughness, gb_v3s((float)spec_color),
                              (float)specular, 0.0f, (float)ior, 0u);
    double gm = gb_bsdf_diffuse_gmean(&bb);
    double diffuse = gm > 0.0 ? gb_bsdf_diffuse_g(&bb, v.z) * gb_bsdf_diffuse_g(&bb, l.z) / gm * base / M_PI : 0.0;
#endif
    double dielectric = diffuse + specular * fr * vis * d;
    double metal = f_metal * vis * d;
    return (1.0 - metallic) * dielectric + metallic * metal;
}

static void test_bsdf_matches_gltf_reference(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(21, 0, 0);
    double worst = 0.0;
    for (int i = 0; i < 20000; ++i) {
        float base = gb_rng_float(&rng), metallic = gb_rng_float(&rng), rough = 0.05f + 0.95f * gb_rng_float(&rng);
        float spec = gb_rng_float(&rng), sc = 2.0f * gb_rng_float(&rng), ior = 1.0f + 1.5f * gb_rng_float(&rng);
        gb_vec3 v = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        gb_vec3 l = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        if (v.z < 1e-3f || l.z < 1e-3f)
            continue;
        gb_bsdf b = gb_bsdf_make(gb_v3s(base), metallic, rough, gb_v3s(sc), spec, 0.0f, ior, 0u);
        double ref = gltf_reference(base, metallic, rough, sc, spec, ior, v, l);
        double got = gb_bsdf_eval(&b, v, l).x;
        double e = rel_err(got, ref);
        if (e > worst)
            worst = e;
        if (e > 1e-4)
            printf("mismatch: base %g metal %g rough %g spec %g sc %g ior %g: %g vs %g\n", base, metallic, rough, spec,
                   sc, ior, got, ref);
        assert_true(e < 1e-4);
        /* Two-sided: the mirrored pair gives the same value. */
        gb_vec3 v2 = gb_v3(v.x, v.y, -v.z), l2 = gb_v3(l.x, l.y, -l.z);
        assert_true(gb_bsdf_eval(&b, v2, l2).x == (float)got);
        /* No non-delta transmission: opposite sides give 0. */
        assert_true(gb_bsdf_eval(&b, v, l2).x == 0.0f);
    }
    printf("eval vs glTF reference: worst relative error %.2e\n", worst);
}

/* The GGX albedo table of bsdf.h against an independent double-precision quadrature of
 * ∫ D G2/(4 μo μi) [1, (1 − v·h)^5] μi dωi at points between the table's nodes. Midpoint rule
 * with 700 rings in cos θi resolves lobes of roughness ≥ 0.45 (α ≥ 0.2) to ~1e-4; bilinear
 * interpolation of the 17×17 table is worst near grazing: 6e-3. And the averages
 * ∫ E 2μ dμ, from a 64-point μ quadrature of the lookups, match the *_avg tables to 1e-3. */
static double quad_lambda(double z, double s2, double a) { return 0.5 * (-1.0 + sqrt(1.0 + a * a * s2 / (z * z))); }
static void quad_albedo(double mu, double a, double *ess, double *ew5)
{
    const int n = 700;
    double wx = sqrt(1.0 - mu * mu), wz = mu, s1 = 0.0, s2 = 0.0;
    for (int i = 0; i < n; ++i) {
        double z = (i + 0.5) / n, r = sqrt(1.0 - z * z);
        for (int j = 0; j < 2 * n; ++j) {
            double p = (j + 0.5) / (2 * n) * 2.0 * M_PI, x = r * cos(p), y = r * sin(p);
            double hx = x + wx, hy = y, hz = z + wz, hl = sqrt(hx * hx + hy * hy + hz * hz);
            hx /= hl, hy /= hl, hz /= hl;
            double t = hz * hz * (a * a - 1.0) + 1.0, d = a * a / (M_PI * t * t);
            double g2 = 1.0 / (1.0 + quad_lambda(wz, wx * wx, a) + quad_lambda(z, x * x + y * y, a));
            double f = d * g2 / (4.0 * wz);
            s1 += f;
            double m1 = 1.0 - (wx * hx + wz * hz), m2 = m1 * m1;
            s2 += f * m2 * m2 * m1;
        }
    }
    *ess = s1 / n * (M_PI / n);
    *ew5 = s2 / n * (M_PI / n);
}

static void test_bsdf_albedo_table(void **state)
{
    (void)state;
    static const float roughs[3] = {0.47f, 0.66f, 0.97f};
    static const float mus[4] = {0.05f, 0.3f, 0.62f, 0.97f};
    for (int r = 0; r < 3; ++r)
        for (int m = 0; m < 4; ++m) {
            double qs, qw;
            float ts, tw;
            quad_albedo(mus[m], (double)roughs[r] * roughs[r], &qs, &qw);
            gb_ggx_albedo(roughs[r], mus[m], &ts, &tw);
            printf("E_ss(r %.2f, mu %.2f): table %.5f quadrature %.5f;  E_w5: %.5f %.5f\n", roughs[r], mus[m], ts,
                   qs, tw, qw);
            assert_true(fabs(ts - qs) < 6e-3 && fabs(tw - qw) < 6e-3);
        }
    for (int r = 0; r <= 10; ++r) {
        float rough = 0.1f * r, as, aw;
        double s = 0.0, w = 0.0;
        for (int k = 0; k < 64; ++k) { /* Gauss–Legendre would be overkill: midpoint in x = sqrt(μ) */
            double x = (k + 0.5) / 64.0, mu = x * x;
            float es, ew;
            gb_ggx_albedo(rough, (float)mu, &es, &ew);
            s += es * 4.0 * x * x * x / 64.0;
            w += ew * 4.0 * x * x * x / 64.0;
        }
        gb_ggx_albedo_avg(rough, &as, &aw);
        assert_true(fabs(s - as) < 1e-3 && fabs(w - aw) < 1e-3);
    }
}

/* specularFactor 0 gives pure Lambert exactly (KHR_materials_specular): f = baseColor/π and the
 * pdf is cos/π, bit for bit, whatever roughness and specularColor. */
static void test_bsdf_specular_zero_is_lambert(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(22, 0, 0);
    for (int i = 0; i < 10000; ++i) {
        gb_vec3 base = gb_v3(gb_rng_float(&rng), gb_rng_float(&rng), gb_rng_float(&rng));
        gb_bsdf b = gb_bsdf_make(base, 0.0f, gb_rng_float(&rng), gb_v3s(3.0f * gb_rng_float(&rng)), 0.0f, 0.0f,
                                 1.0f + gb_rng_float(&rng), 0u);
        gb_vec3 wo = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        gb_vec3 wi = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        gb_vec3 f = gb_bsdf_eval(&b, wo, wi);
        assert_true(f.x == base.x * GB_INV_PI && f.y == base.y * GB_INV_PI && f.z == base.z * GB_INV_PI);
        assert_true(gb_bsdf_pdf(&b, wo, wi) == wi.z * GB_INV_PI);
        assert_false(gb_bsdf_is_delta(&b));
    }
}

/* White furnace for Lambert (base 1, specular 0): ∫ f cos dωi = 1 for every wo. Checked twice:
 * through eval with uniform hemisphere sampling (weight 2cos, sd 0.577, so 5 standard errors),
 * and through gb_bsdf_sample, whose weight is exactly 1 per sample (float rounding: 1e-5). */
static void test_bsdf_lambert_white_furnace(void **state)
{
    (void)state;
    static const float angles[6] = {0.0f, 30.0f, 60.0f, 80.0f, 89.0f, 120.0f};
    gb_bsdf b = make(1, 1, 1, 0.0f, 0.5f, 0.0f, 0.0f, 1.5f, 0u);
    for (int a = 0; a < 6; ++a) {
        gb_vec3 wo = dir_deg(angles[a], 17.0f);
        gb_rng rng = gb_rng_init(23, (gb_u32)a, 0);
        double s = 0.0, mean, se;
        for (int i = 0; i < FURNACE_SAMPLES; ++i) {
            gb_vec3 wi = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
            if (wo.z < 0.0f)
                wi.z = -wi.z;
            s += gb_bsdf_eval(&b, wo, wi).x * fabsf(wi.z) / gb_uniform_hemisphere_pdf();
        }
        s /= FURNACE_SAMPLES;
        albedo_sampled(&b, wo, FURNACE_SAMPLES, 24, &mean, &se);
        printf("lambert theta_o %5.1f: albedo (uniform) %.5f  (sampled) %.6f\n", angles[a], s, mean);
        assert_true(fabs(s - 1.0) < 5.0 * 0.577 / sqrt(FURNACE_SAMPLES));
        assert_true(fabs(mean - 1.0) < 1e-5);
    }
}

/* Energy ≤ 1 for every lobe, over roughness {0.05 … 1} × θo {0 … 89°}: the mean sample weight,
 * an unbiased estimate of the directional albedo, must not exceed 1 by more than 4 standard
 * errors + 1e-4 (float accumulation); for the full dielectric see the table tolerance below. Lower bounds: GGX metal (F = 1) loses energy only to
 * single scattering, which at α ≤ 0.16 (roughness ≤ 0.4) is below ~10% up to 80° and at normal
 * incidence below ~20% for every roughness; smooth glass conserves energy exactly (each weight
 * is exactly 1, R + T = 1). The table is printed. */
/* glTF's literal fresnel_mix gains energy at grazing angles (1.84 measured at 89°, roughness
 * 0.05); the default coupling conserves it. */
#ifdef GB_BSDF_GLTF_LITERAL_MIX
#define GLTF_DIELECTRIC_EXCESS 1.9
#else
#define GLTF_DIELECTRIC_EXCESS 1.0
#endif
static void test_bsdf_energy_table(void **state)
{
    (void)state;
    static const float roughs[6] = {0.05f, 0.1f, 0.2f, 0.4f, 0.7f, 1.0f};
    static const float angles[5] = {0.0f, 30.0f, 60.0f, 80.0f, 89.0f};
    const char *names[6] = {"metal base 1", "dielectric base 1 spec 1", "lambert", "mix m.5 t.5", "thin glass",
                            "volume glass"};
    for (int m = 0; m < 6; ++m) {
        printf("albedo %-26s", names[m]);
        for (int a = 0; a < 5; ++a)
            printf("   %5.1f deg", angles[a]);
        printf("\n");
        for (int r = 0; r < 6; ++r) {
            gb_bsdf b;
            switch (m) {
            case 0: b = make(1, 1, 1, 1.0f, roughs[r], 1.0f, 0.0f, 1.5f, 0u); break;
            case 1: b = make(1, 1, 1, 0.0f, roughs[r], 1.0f, 0.0f, 1.5f, 0u); break;
            case 2: b = make(1, 1, 1, 0.0f, roughs[r], 0.0f, 0.0f, 1.5f, 0u); break;
            case 3: b = make(1, 1, 1, 0.5f, roughs[r], 1.0f, 0.5f, 1.5f, GB_MAT_VOLUME); break;
            case 4: b = make(1, 1, 1, 0.0f, roughs[r], 1.0f, 1.0f, 1.5f, 0u); break;
            default: b = make(1, 1, 1, 0.0f, roughs[r], 1.0f, 1.0f, 1.5f, GB_MAT_VOLUME); break;
            }
            printf("  roughness %4.2f %16s", roughs[r], "");
            for (int a = 0; a < 5; ++a) {
                double mean, se;
                albedo_sampled(&b, dir_deg(angles[a], 40.0f), FURNACE_SAMPLES, 1000u + (gb_u64)(m * 100 + r * 10 + a),
                               &mean, &se);
                printf("  %.4f+-%.4f", mean, se);
                if (m != 1 && m != 3)
                    assert_true(mean <= 1.0 + 4.0 * se + 1e-4);
                else if (m == 3) /* half dielectric: the same table tolerance, halved */
                    assert_true(mean <= 1.0 + 0.5 * (GLTF_DIELECTRIC_EXCESS - 1.0) + 4.0 * se + 6e-3);
                else
                    assert_true(mean <= GLTF_DIELECTRIC_EXCESS + 4.0 * se + 1.2e-2);
                assert_true(mean > 0.25);
                if (m == 0 && roughs[r] <= 0.4f && angles[a] <= 60.0f)
                    assert_true(mean > 0.9);
                if (m == 0 && roughs[r] <= 0.5f && angles[a] == 0.0f)
                    assert_true(mean > 0.9);
                if (m == 2)
                    assert_true(fabs(mean - 1.0) < 1e-5);
#ifndef GB_BSDF_GLTF_LITERAL_MIX
                /* White furnace for the full dielectric: the coupled diffuse takes exactly what
                 * the tabulated specular albedo leaves, so the sum is 1 up to the table's
                 * interpolation error: < 1e-3 except in the near-smooth, near-grazing corner
                 * (roughness ≤ 0.1, θo ≥ 85°) where E_ss has a sharp ridge along √μ ≈ r that the
                 * 33×33 bilinear table smooths (measured +0.94% at roughness 0.05, 89°). */
                if (m == 1) {
                    double tol = roughs[r] <= 0.1f && angles[a] >= 85.0f ? 0.012 : 2e-3;
                    assert_true(fabs(mean - 1.0) < 4.0 * se + tol);
                }
#endif
                if (m >= 4)
                    assert_true(fabs(mean - 1.0) < 1e-5);
            }
            printf("\n");
        }
    }
}

/* Smooth glass: the reflection sample has probability F and the transmission 1 − F (base 1),
 * each with weight exactly 1, so R = pdf_R and T = pdf_T. R + T = 1 (float rounding: 1e-6),
 * R at normal incidence = ((n−1)/(n+1))² (1e-6), thin-walled transmission goes straight through
 * (wi = −wo exactly), the volume refracts by Snell's law (1e-5: float rounding of the refracted
 * vector), and inside beyond the critical angle everything reflects. */
static void test_bsdf_smooth_glass(void **state)
{
    (void)state;
    static const float iors[3] = {1.33f, 1.5f, 2.4f};
    for (int k = 0; k < 3; ++k) {
        float n = iors[k];
        for (int vol = 0; vol < 2; ++vol) {
            gb_bsdf b = make(1, 1, 1, 0.0f, 0.5f, 1.0f, 1.0f, n, vol ? GB_MAT_VOLUME : 0u);
            assert_true(gb_bsdf_is_delta(&b));
            for (int a = 0; a <= 178; a += 2) {
                gb_vec3 wo = dir_deg((float)a + (a == 90 ? 0.5f : 0.0f), 25.0f);
                gb_bsdf_sampled sr = {0}, st = {0};
                int okr = gb_bsdf_sample(&b, wo, 0.0f, 0.3f, 0.3f, &sr);
                int okt = gb_bsdf_sample(&b, wo, 0.9999f, 0.3f, 0.3f, &st);
                assert_true(okr && okt);
                assert_true((sr.flags & GB_SAMPLE_DELTA) && (st.flags & GB_SAMPLE_DELTA));
                assert_false(sr.flags & GB_SAMPLE_TRANSMIT);
                assert_true(sr.wi.x == -wo.x && sr.wi.y == -wo.y && sr.wi.z == wo.z);
                assert_true(fabsf(sr.weight.x - 1.0f) < 1e-6f);
                if (!(st.flags & GB_SAMPLE_TRANSMIT)) {
                    /* Only total internal reflection may refuse transmission. */
                    float cos_crit = sqrtf(1.0f - 1.0f / (n * n));
                    assert_true(vol && wo.z < 0.0f && -wo.z <= cos_crit + 1e-6f);
                    assert_true(sr.pdf == 1.0f);
                    continue;
                }
                assert_true(fabsf(st.weight.x - 1.0f) < 1e-6f);
                assert_true(fabsf(sr.pdf + st.pdf - 1.0f) < 1e-6f);
                assert_true(st.wi.z * wo.z < 0.0f);
                if (!vol) {
                    assert_true(st.wi.x == -wo.x && st.wi.y == -wo.y && st.wi.z == -wo.z);
                } else {
                    float eta = wo.z > 0.0f ? n : 1.0f / n;
                    float sin_o = sqrtf(wo.x * wo.x + wo.y * wo.y), sin_i = sqrtf(st.wi.x * st.wi.x + st.wi.y * st.wi.y);
                    assert_true(fabsf(sin_o - eta * sin_i) < 1e-5f);
                    assert_true(fabsf(gb_vec3_length(st.wi) - 1.0f) < 1e-5f);
                }
                if (a == 0 || a == 178) {
                    float r0 = ((n - 1.0f) / (n + 1.0f)) * ((n - 1.0f) / (n + 1.0f));
                    if (a == 0)
                        assert_true(fabsf(sr.pdf - r0) < 1e-6f);
                    else
                        assert_true(fabsf(sr.pdf - r0) < 2e-4f); /* 2° off normal: F rises by <1e-4 */
                }
            }
        }
    }
    /* Smooth opaque dielectric (mirror F over the coupled diffuse), white: the diffuse albedo is
     * exactly 1 − F(μo), so the albedo is 1 at every angle (4 standard errors). */
    gb_bsdf sd = make(1, 1, 1, 0.0f, 0.0f, 1.0f, 0.0f, 1.5f, 0u);
    for (int a = 0; a < 90; a += 11) {
        double mean, se;
        albedo_sampled(&sd, dir_deg((float)a, 0.0f), FURNACE_SAMPLES, 77u + (gb_u64)a, &mean, &se);
        printf("smooth dielectric theta_o %2d: albedo %.5f +- %.5f\n", a, mean, se);
#ifndef GB_BSDF_GLTF_LITERAL_MIX
        assert_true(fabs(mean - 1.0) < 4.0 * se + 1e-4);
#endif
    }
    /* Tinted glass: transmission carries baseColor, reflection does not. Mean weight over the
     * two branches = R + (1 − R)·tint (1e-6: float). */
    gb_bsdf g = make(0.2f, 0.5f, 0.9f, 0.0f, 0.0f, 1.0f, 1.0f, 1.5f, 0u);
    gb_bsdf_sampled sr, st;
    assert_true(gb_bsdf_sample(&g, gb_v3(0, 0, 1), 0.0f, 0.5f, 0.5f, &sr));
    assert_true(gb_bsdf_sample(&g, gb_v3(0, 0, 1), 0.9999f, 0.5f, 0.5f, &st));
    assert_true(fabsf(sr.pdf * sr.weight.y + st.pdf * st.weight.y - (0.04f + 0.96f * 0.5f)) < 1e-6f);
    assert_true(fabsf(st.weight.x / st.weight.z - 0.2f / 0.9f) < 1e-6f);
}

/* ---------------------------------------------------------------------------------------------
 * chi² of gb_bsdf_sample() against gb_bsdf_pdf(). Delta samples are left out of the histogram:
 * gb_bsdf_pdf() is the density of the non-delta samples only (it integrates to 1 − P(delta)). */
typedef struct bsdf_ctx {
    gb_bsdf b;
    gb_vec3 wo;
    int defensive;
} bsdf_ctx;

static int bsdf_chi2_sample(void *vctx, gb_rng *rng, gb_vec3 *w)
{
    bsdf_ctx *c = vctx;
    gb_bsdf_sampled s;
    float u0 = gb_rng_float(rng), u1 = gb_rng_float(rng), u2 = gb_rng_float(rng);
    int ok = c->defensive ? gb_bsdf_sample_defensive(&c->b, c->wo, u0, u1, u2, &s)
                          : gb_bsdf_sample(&c->b, c->wo, u0, u1, u2, &s);
    if (!ok || (s.flags & GB_SAMPLE_DELTA))
        return 0;
    *w = s.wi;
    return 1;
}

static double bsdf_chi2_pdf(void *vctx, gb_vec3 w)
{
    bsdf_ctx *c = vctx;
    return c->defensive ? gb_bsdf_pdf_defensive(&c->b, c->wo, w) : gb_bsdf_pdf(&c->b, c->wo, w);
}

/* One chi² test of a family of num_tests (Šidák correction). */
static void chi2_family(const char *name, gb_bsdf b, float theta_o, int defensive, gb_u64 seed, int num_tests)
{
    bsdf_ctx c;
    char full[128];
    c.b = b;
    c.wo = dir_deg(theta_o, 30.0f);
    c.defensive = defensive;
    snprintf(full, sizeof full, "%s theta_o %.0f", name, theta_o);
    /* 8 Gauss points per 2.25° cell side resolve GGX lobes down to roughness 0.2 (α = 0.04,
     * ~2.3° wide): the quadrature error is then far below the count noise. */
    assert_true(gb_chi2_run(full, bsdf_chi2_sample, bsdf_chi2_pdf, &c, CHI2_SAMPLES, 8, seed, num_tests));
}

static void chi2_bsdf(const char *name, gb_bsdf b, float theta_o, int defensive, gb_u64 seed)
{
    chi2_family(name, b, theta_o, defensive, seed, NUM_CHI2);
}

static void test_bsdf_chi2(void **state)
{
    (void)state;
    static const float roughs[3] = {0.3f, 0.6f, 1.0f};
    static const float angles[3] = {10.0f, 60.0f, 85.0f};
    int n = 0;
    chi2_bsdf("lambert", make(0.8f, 0.8f, 0.8f, 0, 0.5f, 0, 0, 1.5f, 0u), 30.0f, 0, 1);
    chi2_bsdf("lambert backside", make(0.8f, 0.8f, 0.8f, 0, 0.5f, 0, 0, 1.5f, 0u), 95.0f, 0, 2);
    n += 2;
    for (int r = 0; r < 3; ++r)
        for (int a = 0; a < 3; ++a) {
            char name[64];
            snprintf(name, sizeof name, "metal rough %.1f", roughs[r]);
            chi2_bsdf(name, make(0.9f, 0.6f, 0.3f, 1.0f, roughs[r], 1.0f, 0.0f, 1.5f, 0u), angles[a], 0,
                      10u + (gb_u64)(3 * r + a));
            ++n;
        }
    chi2_bsdf("metal rough 0.2", make(0.9f, 0.6f, 0.3f, 1.0f, 0.2f, 1.0f, 0.0f, 1.5f, 0u), 45.0f, 0, 30);
    chi2_bsdf("metal rough 0.5 backside", make(0.9f, 0.6f, 0.3f, 1.0f, 0.5f, 1.0f, 0.0f, 1.5f, 0u), 120.0f, 0, 31);
    n += 2;
    for (int r = 0; r < 2; ++r)
        for (int a = 0; a < 2; ++a) {
            char name[64];
            float rough = r ? 0.7f : 0.3f, th = a ? 80.0f : 30.0f;
            snprintf(name, sizeof name, "dielectric mix rough %.1f", rough);
            chi2_bsdf(name, make(0.8f, 0.5f, 0.2f, 0.0f, rough, 1.0f, 0.0f, 1.5f, 0u), th, 0, 40u + (gb_u64)(2 * r + a));
            ++n;
        }
    chi2_bsdf("mirror over diffuse (non-delta part)", make(0.5f, 0.5f, 0.5f, 0.0f, 0.0f, 1.0f, 0.0f, 1.5f, 0u), 40.0f,
              0, 50);
    chi2_bsdf("metal .3 glass .35 rough .5", make(0.7f, 0.7f, 0.7f, 0.3f, 0.5f, 1.0f, 0.5f, 1.5f, GB_MAT_VOLUME),
              50.0f, 0, 51);
    chi2_bsdf("defensive dielectric rough .4", make(0.8f, 0.5f, 0.2f, 0.0f, 0.4f, 1.0f, 0.0f, 1.5f, 0u), 70.0f, 1, 52);
    n += 3;
    assert_int_equal(n, NUM_CHI2);
}

/* ---------------------------------------------------------------------------------------------
 * Reciprocity of the reflection lobes, f(wo, wi) = f(wi, wo): the glTF model is symmetric
 * (Fresnel at v·h = l·h, G2 and 4 cos cos symmetric). Float rounding of h and Λ gives ~1e-6;
 * 1e-4 relative. */
static void test_bsdf_reciprocity(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(25, 0, 0);
    for (int i = 0; i < 50000; ++i) {
        gb_bsdf b = gb_bsdf_make(gb_v3(gb_rng_float(&rng), gb_rng_float(&rng), gb_rng_float(&rng)), gb_rng_float(&rng),
                                 gb_rng_float(&rng), gb_v3(gb_rng_float(&rng), 1.0f, 2.0f), gb_rng_float(&rng),
                                 0.5f * gb_rng_float(&rng), 1.0f + gb_rng_float(&rng), GB_MAT_VOLUME);
        gb_vec3 wo = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        gb_vec3 wi = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        if (i & 1) {
            wo.z = -wo.z;
            wi.z = -wi.z;
        }
        gb_vec3 a = gb_bsdf_eval(&b, wo, wi), c = gb_bsdf_eval(&b, wi, wo);
        assert_true(rel_err(a.x, c.x) < 1e-4 && rel_err(a.y, c.y) < 1e-4 && rel_err(a.z, c.z) < 1e-4);
    }
}

/* gb_bsdf_eval_wo (one wo, many wi: the gbgi gathers and weights) returns gb_bsdf_eval's bits:
 * random materials, mirrors (roughness 0) and pure Lambert among them, wo and wi over the whole
 * sphere (both sides, grazing, exactly in the tangent plane). */
static void test_bsdf_eval_wo_matches_eval(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(31, 0, 0);
    for (int i = 0; i < 20000; ++i) {
        float rough = (i % 5 == 0) ? 0.0f : gb_rng_float(&rng);
        float spec = (i % 7 == 0) ? 0.0f : gb_rng_float(&rng), metal = (i % 3 == 0) ? 0.0f : gb_rng_float(&rng);
        gb_bsdf b = gb_bsdf_make(gb_v3(gb_rng_float(&rng), gb_rng_float(&rng), gb_rng_float(&rng)), metal, rough,
                                 gb_v3(gb_rng_float(&rng), 1.0f, 2.0f), spec, (i % 4 == 0) ? 0.3f : 0.0f,
                                 1.0f + gb_rng_float(&rng), 0u);
        gb_vec3 wo = gb_sample_uniform_sphere(gb_rng_float(&rng), gb_rng_float(&rng));
        if (i % 11 == 0)
            wo = gb_vec3_normalize(gb_v3(wo.x, wo.y, 0.0f));
        gb_bsdf_wo c = gb_bsdf_wo_make(&b, wo);
        for (int k = 0; k < 8; ++k) {
            gb_vec3 wi = gb_sample_uniform_sphere(gb_rng_float(&rng), gb_rng_float(&rng));
            if (k == 7)
                wi = gb_vec3_normalize(gb_v3(wi.x, wi.y, 1e-7f));
            gb_vec3 a = gb_bsdf_eval(&b, wo, wi), e = gb_bsdf_eval_wo(&b, &c, wi);
            assert_memory_equal(&a, &e, sizeof a);
        }
    }
}

/* Direction bins (gbgi/bins.h) only where the outgoing radiance has a direction: none for
 * Lambert and for a default glTF dielectric (F0 0.04 over a diffuse base, ~7% glossy), k×k for
 * metals, more the narrower the lobe, and never above 8×8. */
static void test_bsdf_bins_only_for_glossy(void **state)
{
    (void)state;
    gb_bsdf lambert = make(0.8f, 0.8f, 0.8f, 0.0f, 1.0f, 0.0f, 0.0f, 1.5f, 0u);
    gb_bsdf plastic = make(0.75f, 0.75f, 0.7f, 0.0f, 0.5f, 1.0f, 0.0f, 1.5f, 0u);
    gb_bsdf metal_rough = make(0.9f, 0.9f, 0.9f, 1.0f, 0.6f, 1.0f, 0.0f, 1.5f, 0u);
    gb_bsdf metal_glossy = make(0.9f, 0.9f, 0.9f, 1.0f, 0.4f, 1.0f, 0.0f, 1.5f, 0u);
    gb_bsdf metal_sharp = make(0.9f, 0.9f, 0.9f, 1.0f, 0.05f, 1.0f, 0.0f, 1.5f, 0u);
    assert_int_equal(gb_bins_k(&lambert), 1);
    assert_int_equal(gb_bins_k(&plastic), 1);
    assert_true(gb_bins_k(&metal_rough) >= 2);
    assert_true(gb_bins_k(&metal_glossy) > gb_bins_k(&metal_rough));
    assert_int_equal(gb_bins_k(&metal_sharp), 8);
}

enum { SAMPLED_NONDELTA = 1, SAMPLED_DELTA = 2, SAMPLED_TRANSMIT = 4 };

/* Draws one sample of b at wo (defensive or not) with (u0, u1, u2) and asserts the sample
 * conventions of bsdf.h on it (see test_bsdf_sample_consistency); returns SAMPLED_* flags of
 * what it was, 0 when nothing was drawn. */
static int check_sample(const gb_bsdf *b, gb_vec3 wo, int defensive, float u0, float u1, float u2)
{
    gb_bsdf_sampled s;
    int ok = defensive ? gb_bsdf_sample_defensive(b, wo, u0, u1, u2, &s) : gb_bsdf_sample(b, wo, u0, u1, u2, &s);
    int kind = 0;
    if (!ok)
        return 0;
    assert_true(gb_vec3_is_finite(s.weight) && gb_vec3_is_finite(s.wi) && isfinite(s.pdf));
    assert_true(s.pdf > 0.0f);
    assert_true(s.weight.x >= 0.0f && s.weight.y >= 0.0f && s.weight.z >= 0.0f);
    assert_true(fabsf(gb_vec3_length(s.wi) - 1.0f) < 1e-5f);
    if (s.flags & GB_SAMPLE_TRANSMIT) {
        assert_true(s.wi.z * wo.z < 0.0f);
        kind |= SAMPLED_TRANSMIT;
    } else {
        assert_true(s.wi.z * wo.z > 0.0f);
    }
    if (s.flags & GB_SAMPLE_DELTA) {
        assert_true(s.pdf <= 1.0f);
        return kind | SAMPLED_DELTA;
    }
    float pdf = defensive ? gb_bsdf_pdf_defensive(b, wo, s.wi) : gb_bsdf_pdf(b, wo, s.wi);
    gb_vec3 f = gb_bsdf_eval(b, wo, s.wi);
    assert_true(rel_err(pdf, s.pdf) < 1e-6);
    assert_true(rel_err(f.x * fabsf(s.wi.z) / pdf, s.weight.x) < 1e-6 || fabsf(s.weight.x) < 1e-30f);
    assert_true(rel_err(f.z * fabsf(s.wi.z) / pdf, s.weight.z) < 1e-6 || fabsf(s.weight.z) < 1e-30f);
    if (defensive)
        assert_true(s.pdf >= 0.5f * fabsf(s.wi.z) * GB_INV_PI * (1.0f - 1e-6f));
    else
        assert_true(gb_vec3_max_comp(f) > 0.0f);
    return kind | SAMPLED_NONDELTA;
}

/* Every sample is finite with pdf > 0 and a unit wi on the side its flags say; a non-delta
 * sample's pdf is gb_bsdf_pdf(wo, wi) and its weight is gb_bsdf_eval·|cos|/pdf (both computed by
 * the same code on the same values: 1e-6 relative). Same for defensive sampling, whose pdf is
 * also bounded below by ½ cos/π (DESIGN §3). Random materials, wo over the whole sphere. */
static void test_bsdf_sample_consistency(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(26, 0, 0);
    int nondelta = 0, delta = 0, transmit = 0;
    for (int i = 0; i < 200000; ++i) {
        int kind = i % 5;
        float rough = kind == 0 ? 0.0f : kind == 1 ? 0.03f : gb_rng_float(&rng);
        gb_bsdf b = gb_bsdf_make(gb_v3(gb_rng_float(&rng), gb_rng_float(&rng), gb_rng_float(&rng)),
                                 kind == 3 ? 1.0f : gb_rng_float(&rng), rough, gb_v3(1.0f, gb_rng_float(&rng), 1.5f),
                                 gb_rng_float(&rng), kind == 4 ? 0.0f : gb_rng_float(&rng), 1.0f + gb_rng_float(&rng),
                                 (i & 2) ? GB_MAT_VOLUME : 0u);
        gb_vec3 wo = gb_sample_uniform_sphere(gb_rng_float(&rng), gb_rng_float(&rng));
        int defensive = (i & 4) != 0;
        float u0 = gb_rng_float(&rng), u1 = gb_rng_float(&rng), u2 = gb_rng_float(&rng);
        int k = check_sample(&b, wo, defensive, u0, u1, u2);
        nondelta += (k & SAMPLED_NONDELTA) != 0;
        delta += (k & SAMPLED_DELTA) != 0;
        transmit += (k & SAMPLED_TRANSMIT) != 0;
    }
    printf("consistency: %d non-delta, %d delta, %d transmitted samples\n", nondelta, delta, transmit);
    assert_true(nondelta > 50000 && delta > 5000 && transmit > 1000);
}

static int is_delta_of(gb_bsdf b) { return gb_bsdf_is_delta(&b); }

/* is_delta: 1 exactly when every lobe present is a delta. */
static void test_bsdf_is_delta(void **state)
{
    (void)state;
    assert_true(is_delta_of(make(1, 1, 1, 1.0f, 0.0f, 1, 0, 1.5f, 0u)));       /* mirror metal */
    assert_true(is_delta_of(make(1, 1, 1, 1.0f, 0.03f, 1, 0, 1.5f, 0u)));      /* α = 9e-4 */
    assert_false(is_delta_of(make(1, 1, 1, 1.0f, 0.032f, 1, 0, 1.5f, 0u)));    /* α = 1.02e-3 */
    assert_true(is_delta_of(make(1, 1, 1, 0.0f, 0.7f, 1, 1, 1.5f, 0u)));       /* glass */
    assert_true(is_delta_of(make(1, 1, 1, 0.5f, 0.0f, 1, 1, 1.5f, 0u)));       /* glass + mirror */
    assert_false(is_delta_of(make(1, 1, 1, 0.5f, 0.5f, 1, 1, 1.5f, 0u)));      /* glass + rough */
    assert_true(is_delta_of(make(0, 0, 0, 0.0f, 0.0f, 1, 0, 1.5f, 0u)));       /* black varnish */
    assert_false(is_delta_of(make(0.5f, 0.5f, 0.5f, 0.0f, 0.0f, 1, 0, 1.5f, 0u))); /* + diffuse */
    assert_false(is_delta_of(make(1, 1, 1, 0.0f, 0.0f, 0, 0, 1.5f, 0u)));      /* Lambert */
    /* A delta-only BSDF has no value to evaluate. */
    gb_bsdf m = make(1, 1, 1, 1.0f, 0.0f, 1, 0, 1.5f, 0u);
    assert_true(gb_bsdf_eval(&m, dir_deg(30, 0), dir_deg(30, 180)).x == 0.0f);
    assert_true(gb_bsdf_pdf(&m, dir_deg(30, 0), dir_deg(30, 180)) == 0.0f);
}

/* Degenerate inputs never give NaN or Inf: wo in the tangent plane, nearly so, exactly normal;
 * α = 0, at the delta threshold, roughness 1; ior 1 (no interface); NaN material values. */
static void test_bsdf_degenerate_inputs(void **state)
{
    (void)state;
    const float nanf_ = NAN;
    gb_bsdf mats[8] = {
        make(1, 1, 1, 1.0f, 0.0f, 1, 0, 1.5f, 0u),
        make(1, 1, 1, 1.0f, sqrtf(GB_ALPHA_DELTA), 1, 0, 1.5f, 0u),
        make(1, 1, 1, 0.0f, 1.0f, 1, 0, 1.5f, 0u),
        make(1, 1, 1, 0.0f, 0.3f, 1, 1, 1.0f, GB_MAT_VOLUME),
        make(nanf_, 0.5f, 0.5f, nanf_, nanf_, nanf_, nanf_, nanf_, GB_MAT_VOLUME),
        make(0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 1.5f, GB_MAT_VOLUME),
        make(0, 0, 0, 0.0f, 0.5f, 0.0f, 0.0f, 1.5f, 0u), /* black, nothing scatters */
        make(1, 1, 1, 0.0f, 0.0f, 1, 1, 1.5f, 0u),
    };
    gb_vec3 wos[8] = {gb_v3(1, 0, 0), gb_v3(0.6f, -0.8f, 0), gb_v3(1, 0, 1e-8f), gb_v3(1, 0, -1e-7f),
                      gb_v3(0, 0, 1), gb_v3(0, 0, -1), gb_vec3_normalize(gb_v3(1, 0, 2e-6f)), gb_v3(0, 0, 1e-30f)};
    gb_rng rng = gb_rng_init(27, 0, 0);
    for (int m = 0; m < 8; ++m)
        for (int w = 0; w < 8; ++w)
            for (int k = 0; k < 200; ++k) {
                gb_bsdf_sampled s;
                float u0 = k == 0 ? 0.0f : k == 1 ? 0.99999994f : gb_rng_float(&rng);
                float u1 = k == 2 ? 0.0f : gb_rng_float(&rng), u2 = k == 3 ? 0.99999994f : gb_rng_float(&rng);
                gb_vec3 wi = gb_sample_uniform_sphere(gb_rng_float(&rng), gb_rng_float(&rng));
                if (k == 4)
                    wi = wos[w];
                gb_vec3 f = gb_bsdf_eval(&mats[m], wos[w], wi);
                float p = gb_bsdf_pdf(&mats[m], wos[w], wi);
                assert_true(gb_vec3_is_finite(f) && f.x >= 0.0f && isfinite(p) && p >= 0.0f);
                assert_true(gb_vec3_is_finite(gb_bsdf_albedo_hint(&mats[m], wos[w].z)));
                if (gb_bsdf_sample(&mats[m], wos[w], u0, u1, u2, &s))
                    assert_true(gb_vec3_is_finite(s.weight) && gb_vec3_is_finite(s.wi) && s.pdf > 0.0f);
                if (gb_bsdf_sample_defensive(&mats[m], wos[w], u0, u1, u2, &s))
                    assert_true(gb_vec3_is_finite(s.weight) && gb_vec3_is_finite(s.wi) && s.pdf > 0.0f);
            }
    /* wo exactly in the tangent plane scatters nothing. */
    gb_bsdf_sampled s;
    assert_false(gb_bsdf_sample(&mats[2], gb_v3(1, 0, 0), 0.5f, 0.5f, 0.5f, &s));
    /* The black BSDF absorbs. */
    assert_false(gb_bsdf_sample(&mats[6], gb_v3(0, 0, 1), 0.5f, 0.5f, 0.5f, &s));
    assert_false(gb_bsdf_is_delta(&mats[6]));
}

/* ---------------------------------------------------------------------------------------------
 * KHR_materials_clearcoat (gb_bsdf_add_coat). */

static gb_bsdf coated(gb_bsdf b, float clearcoat, float roughness)
{
    gb_bsdf_add_coat(&b, clearcoat, roughness);
    return b;
}

/* The coat's lobe in the extension's own form, independent of bsdf.h: D and V = G2/(4 |n·l|
 * |n·v|) of GGX with α_c = roughness² (as in gltf_reference), F_c = 0.04 + 0.96 (1 − n·v)^5. */
static double coat_reference(double c, double rough_c, double base_f, gb_vec3 v, gb_vec3 l)
{
    double a = rough_c * rough_c, a2 = a * a;
    double hx = v.x + l.x, hy = v.y + l.y, hz = v.z + l.z, hl = sqrt(hx * hx + hy * hy + hz * hz);
    double nh = hz / hl, nv = v.z, nl = l.z;
    double d = a2 / (M_PI * pow(nh * nh * (a2 - 1.0) + 1.0, 2.0));
    double vis = 0.5 / (nl * sqrt(nv * nv * (1.0 - a2) + a2) + nv * sqrt(nl * nl * (1.0 - a2) + a2));
    double fc = 0.04 + 0.96 * pow(1.0 - nv, 5.0);
    return (1.0 - c * fc) * base_f + c * fc * vis * d;
}

/* The coated value is the extension's mix of the base and the coat (coat_reference) over random
 * bases, coats and directions, 1e-4 relative as test_bsdf_matches_gltf_reference; the mirrored
 * pair gives the same value (two-sided), and a coat of factor 0 changes nothing, bit for bit. */
static void test_bsdf_coat_matches_extension(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(41, 0, 0);
    double worst = 0.0;
    for (int i = 0; i < 20000; ++i) {
        float base = gb_rng_float(&rng), metallic = gb_rng_float(&rng), rough = 0.05f + 0.95f * gb_rng_float(&rng);
        float spec = gb_rng_float(&rng), c = gb_rng_float(&rng), rc = 0.05f + 0.95f * gb_rng_float(&rng);
        gb_vec3 v = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        gb_vec3 l = gb_sample_uniform_hemisphere(gb_rng_float(&rng), gb_rng_float(&rng));
        if (v.z < 1e-3f || l.z < 1e-3f)
            continue;
        gb_bsdf b = gb_bsdf_make(gb_v3s(base), metallic, rough, gb_v3s(1.0f), spec, 0.0f, 1.5f, 0u);
        gb_bsdf bc = coated(b, c, rc);
        double ref = coat_reference(c, rc, gb_bsdf_eval(&b, v, l).x, v, l);
        double got = gb_bsdf_eval(&bc, v, l).x;
        worst = fmax(worst, rel_err(got, ref));
        assert_true(rel_err(got, ref) < 1e-4);
        gb_vec3 v2 = gb_v3(v.x, v.y, -v.z), l2 = gb_v3(l.x, l.y, -l.z);
        assert_true(gb_bsdf_eval(&bc, v2, l2).x == (float)got);
        gb_bsdf b0 = coated(b, 0.0f, rc);
        assert_memory_equal(&b0, &b, sizeof b);
    }
    printf("coated eval vs the extension's formula: worst relative error %.2e\n", worst);
}

/* Directional albedo of coated BSDFs (sampled, delta coat included): over a white Lambert base
 * a mirror coat gives exactly 1 at every angle (c·F_c reflected, (1 − c·F_c) of 1 under it),
 * a rough coat 1 − c·F_c(μo)·(1 − E_ss(α_c, μo)) with E_ss from the independent quadrature
 * of test_bsdf_albedo_table (the coat loses GGX's multiple scattering, as the extension's
 * single lobe does), within 4 standard errors + 2e-3 (the table's interpolation under the
 * sampling weights); over a white rough metal, a glass and a black base, at most 1. */
static void test_bsdf_coat_furnace(void **state)
{
    (void)state;
    static const float angles[5] = {0.0f, 30.0f, 60.0f, 80.0f, 88.0f};
    gb_bsdf white = make(1, 1, 1, 0.0f, 1.0f, 0.0f, 0.0f, 1.5f, 0u);
    for (int a = 0; a < 5; ++a) {
        gb_vec3 wo = dir_deg(angles[a], 10.0f);
        double m, se;
        gb_bsdf mirror = coated(white, 1.0f, 0.0f);
        albedo_sampled(&mirror, wo, FURNACE_SAMPLES, 60u + (gb_u64)a, &m, &se);
        printf("mirror coat over white, theta %.0f: albedo %.5f (se %.5f)\n", angles[a], m, se);
        assert_true(fabs(m - 1.0) < 4.0 * se + 1e-5);
        for (int r = 0; r < 2; ++r) {
            float rc = r ? 0.8f : 0.5f, c = r ? 0.6f : 1.0f;
            double ess, ew5, mu = wo.z, fc = 0.04 + 0.96 * pow(1.0 - mu, 5.0);
            quad_albedo(mu > 1e-3 ? mu : 1e-3, (double)rc * rc, &ess, &ew5);
            double expect = 1.0 - c * fc * (1.0 - ess);
            gb_bsdf rough = coated(white, c, rc);
            albedo_sampled(&rough, wo, FURNACE_SAMPLES, 70u + (gb_u64)(2 * a + r), &m, &se);
            printf("coat %.1f rough %.1f over white, theta %.0f: albedo %.5f (se %.5f), expected %.5f\n", c, rc,
                   angles[a], m, se, expect);
            assert_true(fabs(m - expect) < 4.0 * se + 2e-3);
        }
        gb_bsdf others[3] = {coated(make(1, 1, 1, 1.0f, 0.3f, 1.0f, 0.0f, 1.5f, 0u), 1.0f, 0.3f),
                             coated(make(1, 1, 1, 0.0f, 0.0f, 1.0f, 1.0f, 1.5f, GB_MAT_VOLUME), 1.0f, 0.2f),
                             coated(make(0, 0, 0, 0.0f, 0.5f, 0.0f, 0.0f, 1.5f, 0u), 1.0f, 0.4f)};
        for (int k = 0; k < 3; ++k) {
            albedo_sampled(&others[k], wo, FURNACE_SAMPLES, 90u + (gb_u64)(3 * a + k), &m, &se);
            assert_true(m <= 1.0 + 4.0 * se);
        }
    }
}

/* chi² of coated BSDFs, gb_bsdf_sample() against gb_bsdf_pdf() (delta samples left out, as in
 * test_bsdf_chi2): the coat's lobe choice and the base's mixture must give the pdf that
 * gb_bsdf_pdf() claims. A family of its own, Šidák-corrected for its NUM_COAT_CHI2 tests (the
 * thresholds of test_bsdf_chi2 are not touched); coat roughness ≥ 0.2 as there. */
#define NUM_COAT_CHI2 6
static void chi2_coat(const char *name, gb_bsdf b, float theta_o, int defensive, gb_u64 seed)
{
    chi2_family(name, b, theta_o, defensive, seed, NUM_COAT_CHI2);
}

static void test_bsdf_coat_chi2(void **state)
{
    (void)state;
    gb_bsdf lambert = make(0.8f, 0.6f, 0.4f, 0.0f, 1.0f, 0.0f, 0.0f, 1.5f, 0u);
    gb_bsdf plastic = make(0.8f, 0.5f, 0.2f, 0.0f, 0.5f, 1.0f, 0.0f, 1.5f, 0u);
    chi2_coat("coat 0.3 over lambert", coated(lambert, 1.0f, 0.3f), 30.0f, 0, 101);
    chi2_coat("coat 0.3 over lambert", coated(lambert, 1.0f, 0.3f), 75.0f, 0, 102);
    chi2_coat("coat 0.5 over metal 0.4", coated(make(0.9f, 0.6f, 0.3f, 1.0f, 0.4f, 1.0f, 0.0f, 1.5f, 0u), 0.7f, 0.5f),
              50.0f, 0, 103);
    chi2_coat("mirror coat over plastic (non-delta part)", coated(plastic, 1.0f, 0.0f), 40.0f, 0, 104);
    chi2_coat("coat 0.2 over black", coated(make(0, 0, 0, 0.0f, 0.5f, 0.0f, 0.0f, 1.5f, 0u), 1.0f, 0.2f), 60.0f, 0,
              105);
    chi2_coat("defensive coat 0.4 over plastic", coated(plastic, 0.8f, 0.4f), 70.0f, 1, 106);
}

/* Random coated materials (rough and mirror coats, over every kind of base) keep the sample
 * conventions of test_bsdf_sample_consistency (check_sample), and gb_bsdf_eval_wo returns
 * gb_bsdf_eval's bits for them. */
static void test_bsdf_coat_consistency(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(43, 0, 0);
    int nondelta = 0, delta = 0;
    for (int i = 0; i < 100000; ++i) {
        int kind = i % 5;
        float rough = kind == 0 ? 0.0f : gb_rng_float(&rng);
        gb_bsdf b = gb_bsdf_make(gb_v3(gb_rng_float(&rng), gb_rng_float(&rng), gb_rng_float(&rng)),
                                 kind == 3 ? 1.0f : gb_rng_float(&rng), rough, gb_v3s(1.0f), gb_rng_float(&rng),
                                 kind == 4 ? gb_rng_float(&rng) : 0.0f, 1.0f + gb_rng_float(&rng),
                                 (i & 2) ? GB_MAT_VOLUME : 0u);
        b = coated(b, 0.05f + 0.95f * gb_rng_float(&rng), (i & 8) ? 0.0f : gb_rng_float(&rng));
        gb_vec3 wo = gb_sample_uniform_sphere(gb_rng_float(&rng), gb_rng_float(&rng));
        gb_bsdf_wo c = gb_bsdf_wo_make(&b, wo);
        gb_vec3 wt = gb_sample_uniform_sphere(gb_rng_float(&rng), gb_rng_float(&rng));
        gb_vec3 ea = gb_bsdf_eval(&b, wo, wt), eb = gb_bsdf_eval_wo(&b, &c, wt);
        assert_memory_equal(&ea, &eb, sizeof ea);
        float u0 = gb_rng_float(&rng), u1 = gb_rng_float(&rng), u2 = gb_rng_float(&rng);
        int k = check_sample(&b, wo, (i & 4) != 0, u0, u1, u2);
        nondelta += (k & SAMPLED_NONDELTA) != 0;
        delta += (k & SAMPLED_DELTA) != 0;
    }
    printf("coat consistency: %d non-delta, %d delta samples\n", nondelta, delta);
    assert_true(nondelta > 30000 && delta > 5000);
}

/* A coat is a delta lobe below GB_ALPHA_DELTA: a mirror coat over a mirror, over glass or over
 * nothing is a delta BSDF; over anything rough, or rough itself, it is not. A coat is never
 * Lambert, and a coated vertex is near-specular in gbgi when its coat is narrower than the
 * threshold (gbgi/records.h). */
static void test_bsdf_coat_is_delta(void **state)
{
    (void)state;
    assert_true(is_delta_of(coated(make(1, 1, 1, 1.0f, 0.0f, 1, 0, 1.5f, 0u), 1.0f, 0.0f)));  /* over mirror */
    assert_true(is_delta_of(coated(make(1, 1, 1, 0.0f, 0.7f, 1, 1, 1.5f, 0u), 0.5f, 0.03f))); /* over glass */
    assert_true(is_delta_of(coated(make(0, 0, 0, 0.0f, 0.5f, 0, 0, 1.5f, 0u), 1.0f, 0.0f)));  /* over nothing */
    assert_false(is_delta_of(coated(make(1, 1, 1, 1.0f, 0.0f, 1, 0, 1.5f, 0u), 1.0f, 0.2f))); /* rough coat */
    assert_false(is_delta_of(coated(make(1, 1, 1, 0.0f, 1.0f, 0, 0, 1.5f, 0u), 1.0f, 0.0f))); /* over Lambert */
    gb_bsdf lc = coated(make(1, 1, 1, 0.0f, 1.0f, 0, 0, 1.5f, 0u), 1.0f, 0.03f);
    assert_false(gb_bsdf_is_lambert(&lc));
    assert_true(gb_bsdf_scatters(&lc));
    assert_true(gb_bsdf_is_near_specular(&lc, 0.15f, 1));
    assert_false(gb_bsdf_mostly_diffuse(&lc));
    gb_bsdf black = coated(make(0, 0, 0, 0.0f, 0.5f, 0, 0, 1.5f, 0u), 1.0f, 0.5f);
    assert_true(gb_bsdf_scatters(&black));
}

/* ---------------------------------------------------------------------------------------------
 * Kernel against host (STYLE B5): kernels/test/bsdf_probe.cl evaluates the same header on the
 * first OpenCL device (PoCL here) for 20000 seeded inputs; every output must match the host
 * within 2e-3 relative + 1e-5 absolute: OpenCL allows a few ulp in sqrt/div/sin/cos and may
 * contract to FMA; 1 − cos terms near grazing amplify that, and a sampled direction's
 * z = sqrt(1 − x² − y²) near the rim carries an absolute error ~1e-7/z into small pdfs.
 * Discrete outputs (sample taken, flags, is_delta) may differ only where a uniform number falls
 * within rounding of a lobe boundary: at most 0.1% of inputs (0 measured). Skipped without a
 * device (GBGI_REQUIRE_DEVICE=1 makes that a failure) and under sanitizers (PoCL's in-process
 * compiler is not built for ASan/LSan). */
#ifndef GB_TEST_SANITIZE
#define PROBE_N 20000
static void probe_inputs(float *par, float *dirs)
{
    gb_rng r = gb_rng_init(5, 5, 5);
    for (int i = 0; i < PROBE_N; ++i) {
        float *q = par + 16 * i;
        for (int j = 0; j < 16; ++j)
            q[j] = gb_rng_float(&r);
        q[4] = i % 4 == 0 ? 0.0f : q[4];  /* mirrors */
        q[9] = i % 3 == 0 ? 0.0f : q[9];  /* opaque */
        q[10] = 1.0f + q[10];             /* ior */
        q[11] = (float)(i & 2);           /* GB_MAT_VOLUME on half */
        q[15] = i % 3 == 1 ? q[15] : 0.0f; /* a clearcoat on a third */
        gb_vec3 wo = gb_sample_uniform_sphere(gb_rng_float(&r), gb_rng_float(&r));
        gb_vec3 wi = gb_sample_uniform_sphere(gb_rng_float(&r), gb_rng_float(&r));
        if (i & 1)
            wi.z = copysignf(wi.z, wo.z);
        gb_vec3_store(dirs, 2u * (gb_u32)i, wo);
        gb_vec3_store(dirs, 2u * (gb_u32)i + 1u, wi);
    }
}

static void probe_host(const float *q, const float *dirs, int i, float *h, float *h2)
{
    gb_bsdf b = gb_bsdf_make(gb_v3(q[0], q[1], q[2]), q[3], q[4], gb_v3(q[5], q[6], q[7]), q[8], q[9], q[10],
                             (gb_u32)q[11]);
    gb_bsdf_add_coat(&b, q[15], q[15] * q[15]);
    gb_vec3 wo = gb_vec3_load(dirs, 2u * (gb_u32)i), wi = gb_vec3_load(dirs, 2u * (gb_u32)i + 1u);
    gb_vec3 f = gb_bsdf_eval(&b, wo, wi);
    gb_bsdf_sampled s;
    int ok = gb_bsdf_sample(&b, wo, q[12], q[13], q[14], &s);
    if (!ok) {
        s.wi = s.weight = gb_v3s(0.0f);
        s.pdf = 0.0f;
        s.flags = 0u;
    }
    float v[16] = {f.x, f.y, f.z, gb_bsdf_pdf(&b, wo, wi), (float)gb_bsdf_is_delta(&b), (float)ok, s.wi.x, s.wi.y,
                   s.wi.z, s.weight.x, s.weight.y, s.weight.z, s.pdf, (float)s.flags,
                   gb_vec3_dot(gb_oct_decode(gb_oct_encode(wo)), wo), gb_bsdf_pdf_defensive(&b, wo, wi)};
    memcpy(h, v, sizeof v);
    ok = gb_bsdf_sample_defensive(&b, wo, q[12], q[13], q[14], &s);
    h2[0] = ok ? s.pdf : 0.0f;
    h2[1] = ok ? gb_bsdf_mean3(s.weight) : 0.0f;
    h2[2] = gb_bsdf_mean3(gb_bsdf_albedo_hint(&b, wo.z));
    h2[3] = 0.0f;
}
#endif

static void test_bsdf_device_matches_host(void **state)
{
    (void)state;
#ifdef GB_TEST_SANITIZE
    skip();
#else
    const char *root = getenv("GBGI_SOURCE_DIR");
    const char *req = getenv("GBGI_REQUIRE_DEVICE");
    int require = req && req[0] == '1';
    cl_platform_id pl;
    cl_device_id dev;
    cl_uint np = 0;
    cl_int e;
    if (!root || clGetPlatformIDs(1, &pl, &np) != CL_SUCCESS || np == 0 ||
        clGetDeviceIDs(pl, CL_DEVICE_TYPE_ALL, 1, &dev, NULL) != CL_SUCCESS) {
        printf("no OpenCL device (or GBGI_SOURCE_DIR unset): skipped\n");
        if (require)
            fail_msg("GBGI_REQUIRE_DEVICE=1 but no OpenCL device");
        skip();
        return;
    }
    char path[4096], opts[4200], name[256];
    snprintf(path, sizeof path, "%s/kernels/test/bsdf_probe.cl", root);
    snprintf(opts, sizeof opts, "-cl-std=CL1.2 -Werror -I %s/kernels", root);
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    char *src = calloc(1, 1 << 20);
    size_t n = fread(src, 1, (1 << 20) - 1, fp);
    fclose(fp);
    assert_true(n > 0);
    clGetDeviceInfo(dev, CL_DEVICE_NAME, sizeof name, name, NULL);
    cl_context ctx = clCreateContext(NULL, 1, &dev, NULL, NULL, &e);
    assert_int_equal(e, CL_SUCCESS);
    cl_command_queue q = clCreateCommandQueue(ctx, dev, 0, &e);
    assert_int_equal(e, CL_SUCCESS);
    const char *ps = src;
    cl_program prog = clCreateProgramWithSource(ctx, 1, &ps, NULL, &e);
    assert_int_equal(e, CL_SUCCESS);
    e = clBuildProgram(prog, 1, &dev, opts, NULL, NULL);
    if (e != CL_SUCCESS) {
        static char log[1 << 16];
        clGetProgramBuildInfo(prog, dev, CL_PROGRAM_BUILD_LOG, sizeof log, log, NULL);
        printf("bsdf_probe.cl build failed on %s with \"%s\":\n%s\n", name, opts, log);
    }
    assert_int_equal(e, CL_SUCCESS);
    cl_kernel k = clCreateKernel(prog, "gb_bsdf_probe", &e);
    assert_int_equal(e, CL_SUCCESS);
    float *par = calloc(16 * PROBE_N, sizeof(float)), *dirs = calloc(6 * PROBE_N, sizeof(float));
    float *out = calloc(16 * PROBE_N, sizeof(float)), *out2 = calloc(4 * PROBE_N, sizeof(float));
    probe_inputs(par, dirs);
    cl_mem bp = clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, 16 * PROBE_N * sizeof(float), par, &e);
    cl_mem bd = clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, 6 * PROBE_N * sizeof(float), dirs, &e);
    cl_mem bo = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY, 16 * PROBE_N * sizeof(float), NULL, &e);
    cl_mem bo2 = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY, 4 * PROBE_N * sizeof(float), NULL, &e);
    cl_uint cnt = PROBE_N;
    size_t global = PROBE_N;
    clSetKernelArg(k, 0, sizeof bp, &bp);
    clSetKernelArg(k, 1, sizeof bd, &bd);
    clSetKernelArg(k, 2, sizeof bo, &bo);
    clSetKernelArg(k, 3, sizeof bo2, &bo2);
    clSetKernelArg(k, 4, sizeof cnt, &cnt);
    assert_int_equal(clEnqueueNDRangeKernel(q, k, 1, NULL, &global, NULL, 0, NULL, NULL), CL_SUCCESS);
    assert_int_equal(clEnqueueReadBuffer(q, bo, CL_TRUE, 0, 16 * PROBE_N * sizeof(float), out, 0, NULL, NULL),
                     CL_SUCCESS);
    assert_int_equal(clEnqueueReadBuffer(q, bo2, CL_TRUE, 0, 4 * PROBE_N * sizeof(float), out2, 0, NULL, NULL),
                     CL_SUCCESS);
    double worst = 0.0;
    int discrete = 0;
    for (int i = 0; i < PROBE_N; ++i) {
        float h[20];
        float d[20];
        memcpy(d, out + 16 * i, 16 * sizeof(float));
        memcpy(d + 16, out2 + 4 * i, 4 * sizeof(float));
        probe_host(par + 16 * i, dirs, i, h, h + 16);
        if (h[4] != d[4] || h[5] != d[5] || h[13] != d[13] || (h[16] > 0.0f) != (d[16] > 0.0f)) {
            ++discrete;
            continue;
        }
        for (int j = 0; j < 20; ++j) {
            double diff = fabs(h[j] - d[j]), scale = fmax(fabs(h[j]), fabs(d[j]));
            worst = fmax(worst, diff / fmax(scale, 1e-3));
            if (diff > 2e-3 * scale + 1e-5)
                printf("input %d output %d: host %g device %g\n", i, j, h[j], d[j]);
            assert_true(diff <= 2e-3 * scale + 1e-5);
        }
    }
    printf("%s: worst relative difference (floor 1e-3) %.2e, %d discrete mismatches of %d\n", name, worst, discrete, PROBE_N);
    assert_true(discrete <= PROBE_N / 1000);
    clReleaseMemObject(bo2);
    clReleaseMemObject(bo);
    clReleaseMemObject(bd);
    clReleaseMemObject(bp);
    clReleaseKernel(k);
    clReleaseProgram(prog);
    clReleaseCommandQueue(q);
    clReleaseContext(ctx);
    free(out2);
    free(out);
    free(dirs);
    free(par);
    free(src);
#endif
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bsdf_matches_gltf_reference),
        cmocka_unit_test(test_bsdf_albedo_table),
        cmocka_unit_test(test_bsdf_specular_zero_is_lambert),
        cmocka_unit_test(test_bsdf_lambert_white_furnace),
        cmocka_unit_test(test_bsdf_energy_table),
        cmocka_unit_test(test_bsdf_smooth_glass),
        cmocka_unit_test(test_bsdf_chi2),
        cmocka_unit_test(test_bsdf_reciprocity),
        cmocka_unit_test(test_bsdf_eval_wo_matches_eval),
        cmocka_unit_test(test_bsdf_bins_only_for_glossy),
        cmocka_unit_test(test_bsdf_sample_consistency),
        cmocka_unit_test(test_bsdf_is_delta),
        cmocka_unit_test(test_bsdf_degenerate_inputs),
        cmocka_unit_test(test_bsdf_coat_matches_extension),
        cmocka_unit_test(test_bsdf_coat_furnace),
        cmocka_unit_test(test_bsdf_coat_chi2),
        cmocka_unit_test(test_bsdf_coat_consistency),
        cmocka_unit_test(test_bsdf_coat_is_delta),
        cmocka_unit_test(test_bsdf_device_matches_host),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
