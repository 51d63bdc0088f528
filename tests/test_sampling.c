/* SPDX-License-Identifier: MIT */
/* Tests of kernels/common/sampling.h: chi² of every direction sampler against its pdf (pbrt-v4's
 * test), normalisation of the GGX terms, Fresnel identities, MIS weights, octahedral packing and
 * uniform triangle sampling.
 *
 * The first part (up to GB_CHI2_ONLY) is the chi² machinery; tests/test_bsdf.c includes this file
 * with GB_CHI2_ONLY defined to reuse it, since each test binary is built from its own file. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/rng.h"
#include "common/sampling.h"

/* ---------------------------------------------------------------------------------------------
 * Chi² goodness of fit for spherical samplers (pbrt-v4 src/pbrt/util/sampling_test / Jakob's
 * Mitsuba test): histogram N samples over a θ×φ grid, integrate the pdf over each cell
 * numerically, pool the cells whose expected count is below 5 (the chi² approximation needs
 * that), and accept when the p-value exceeds the significance level after Šidák correction for
 * the number of tests in the binary. */

#define GB_CHI2_THETA_RES 80
#define GB_CHI2_PHI_RES 160
#define GB_CHI2_MIN_EXPECTED 5.0
#define GB_CHI2_SIGNIFICANCE 0.01

/* Sampler: draws one direction from two uniforms. Returns 0 when no sample is produced (those
 * count as missing mass, matched by a pdf that integrates to less than 1). */
typedef int (*gb_chi2_sample_fn)(void *ctx, gb_rng *rng, gb_vec3 *w);
/* Solid-angle pdf of the sampler. */
typedef double (*gb_chi2_pdf_fn)(void *ctx, gb_vec3 w);

/* Regularised lower incomplete gamma P(a, x) (Numerical Recipes gammp: series below a+1,
 * Lentz continued fraction above), in double. */
static double chi2_gammp(double a, double x)
{
    double gln = lgamma(a);
    if (x <= 0.0)
        return 0.0;
    if (x < a + 1.0) {
        double ap = a, sum = 1.0 / a, del = sum;
        for (int n = 0; n < 100000; ++n) {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if (fabs(del) < fabs(sum) * 1e-15)
                break;
        }
        return sum * exp(-x + a * log(x) - gln);
    } else {
        double b = x + 1.0 - a, c = 1.0 / 1e-300, d = 1.0 / b, h = d;
        for (int i = 1; i < 100000; ++i) {
            double an = -i * (i - a), del;
            b += 2.0;
            d = an * d + b;
            if (fabs(d) < 1e-300)
                d = 1e-300;
            c = b + an / c;
            if (fabs(c) < 1e-300)
                c = 1e-300;
            d = 1.0 / d;
            del = d * c;
            h *= del;
            if (fabs(del - 1.0) < 1e-15)
                break;
        }
        return 1.0 - exp(-x + a * log(x) - gln) * h;
    }
}

static gb_vec3 chi2_dir(double theta, double phi)
{
    double st = sin(theta);
    return gb_v3((float)(st * cos(phi)), (float)(st * sin(phi)), (float)cos(theta));
}

/* Gauss–Legendre nodes and weights on [0, 1] (Numerical Recipes gauleg). Its nodes are inside
 * the interval, so a pdf that jumps at a cell edge (the z = 0 rim of a reflection lobe, the rim
 * of a cone placed on a cell boundary) is integrated exactly as the cell sees it. */
static void chi2_gauss_legendre(int n, double *x, double *w)
{
    for (int i = 0; i < (n + 1) / 2; ++i) {
        double z = cos(M_PI * (i + 0.75) / (n + 0.5)), z1, pp;
        do {
            double p1 = 1.0, p2 = 0.0;
            for (int j = 0; j < n; ++j) {
                double p3 = p2;
                p2 = p1;
                p1 = ((2.0 * j + 1.0) * z * p2 - j * p3) / (j + 1);
            }
            pp = n * (z * p1 - p2) / (z * z - 1.0);
            z1 = z;
            z = z1 - p1 / pp;
        } while (fabs(z - z1) > 1e-15);
        x[i] = 0.5 * (1.0 - z);
        x[n - 1 - i] = 0.5 * (1.0 + z);
        w[i] = w[n - 1 - i] = 1.0 / ((1.0 - z * z) * pp * pp);
    }
}

/* Expected count of every cell: N · ∫ pdf sinθ dθ dφ by a `gl`-point Gauss–Legendre rule per
 * cell side (gl ≤ 16). */
static void chi2_expected(gb_chi2_pdf_fn pdf, void *ctx, double n, int gl, double *exp_freq)
{
    const double dt = M_PI / GB_CHI2_THETA_RES, dp = 2.0 * M_PI / GB_CHI2_PHI_RES;
    double x[16], w[16];
    chi2_gauss_legendre(gl, x, w);
    for (int it = 0; it < GB_CHI2_THETA_RES; ++it) {
        for (int ip = 0; ip < GB_CHI2_PHI_RES; ++ip) {
            double t0 = it * dt, p0 = ip * dp, sum = 0.0;
            for (int a = 0; a < gl; ++a) {
                double th = t0 + x[a] * dt, st = sin(th);
                for (int c = 0; c < gl; ++c)
                    sum += w[a] * w[c] * st * pdf(ctx, chi2_dir(th, p0 + x[c] * dp));
            }
            exp_freq[it * GB_CHI2_PHI_RES + ip] = n * sum * dt * dp;
        }
    }
}

static int chi2_cmp(const void *a, const void *b)
{
    double x = ((const double *)a)[0], y = ((const double *)b)[0];
    return x < y ? -1 : x > y ? 1 : 0;
}

/* Runs one chi² test; returns 1 when accepted. num_tests is the number of chi² tests in the
 * binary (Šidák: each runs at 1 − (1 − 0.01)^(1/num_tests)). Prints the statistic. */
static int gb_chi2_run(const char *name, gb_chi2_sample_fn sample, gb_chi2_pdf_fn pdf, void *ctx, int num_samples,
                       int gl_points, gb_u64 seed, int num_tests)
{
    const int cells = GB_CHI2_THETA_RES * GB_CHI2_PHI_RES;
    double *obs = calloc((size_t)cells, sizeof(double));
    double *expf = calloc((size_t)cells, sizeof(double));
    double *pairs = calloc((size_t)cells * 2, sizeof(double));
    gb_rng rng = gb_rng_init(seed, 0x5eed, 0);
    double chsq = 0.0, pooled_obs = 0.0, pooled_exp = 0.0, pval, alpha;
    int dof = 0, pooled = 0, ok = 1, produced = 0;

    for (int i = 0; i < num_samples; ++i) {
        gb_vec3 w;
        if (!sample(ctx, &rng, &w))
            continue;
        double z = fmin(fmax((double)w.z, -1.0), 1.0);
        double theta = acos(z), phi = atan2((double)w.y, (double)w.x);
        if (phi < 0.0)
            phi += 2.0 * M_PI;
        int it = (int)(theta / M_PI * GB_CHI2_THETA_RES), ip = (int)(phi / (2.0 * M_PI) * GB_CHI2_PHI_RES);
        it = it < 0 ? 0 : it >= GB_CHI2_THETA_RES ? GB_CHI2_THETA_RES - 1 : it;
        ip = ip < 0 ? 0 : ip >= GB_CHI2_PHI_RES ? GB_CHI2_PHI_RES - 1 : ip;
        obs[it * GB_CHI2_PHI_RES + ip] += 1.0;
        ++produced;
    }
    chi2_expected(pdf, ctx, (double)num_samples, gl_points, expf);

    for (int i = 0; i < cells; ++i) {
        pairs[2 * i] = expf[i];
        pairs[2 * i + 1] = obs[i];
    }
    qsort(pairs, (size_t)cells, 2 * sizeof(double), chi2_cmp);
    for (int i = 0; i < cells; ++i) {
        double e = pairs[2 * i], o = pairs[2 * i + 1];
        if (e <= 0.0) {
            /* A cell the pdf says is empty must get no sample (pbrt fails here too, beyond a
             * tiny allowance for quadrature at the cell's rim: none is allowed). */
            if (o > 0.0) {
                printf("%s: %g samples in a cell with expected frequency 0\n", name, o);
                ok = 0;
            }
        } else if (e < GB_CHI2_MIN_EXPECTED) {
            pooled_obs += o;
            pooled_exp += e;
            ++pooled;
        } else if (pooled_exp > 0.0 && pooled_exp < GB_CHI2_MIN_EXPECTED) {
            /* Keep filling the pool with the next (smallest) cells until it is big enough. */
            pooled_obs += o;
            pooled_exp += e;
            ++pooled;
        } else {
            chsq += (o - e) * (o - e) / e;
            ++dof;
        }
    }
    if (pooled_exp > 0.0) {
        chsq += (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp;
        ++dof;
    }
    dof -= 1;
    alpha = 1.0 - pow(1.0 - GB_CHI2_SIGNIFICANCE, 1.0 / num_tests);
    pval = dof > 0 ? 1.0 - chi2_gammp(dof / 2.0, chsq / 2.0) : 1.0;
    printf("chi2 %-40s produced %7d  chi2 %10.1f  dof %5d  pooled %5d  p %.4f  (alpha %.5f)%s\n", name, produced,
           chsq, dof, pooled, pval, alpha, pval < alpha || !ok ? "  REJECTED" : "");
    if (dof <= 0 || pval < alpha)
        ok = 0;
    free(obs);
    free(expf);
    free(pairs);
    return ok;
}

#ifndef GB_CHI2_ONLY

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>

/* Number of chi² tests in this binary, for the Šidák correction. */
#define NUM_CHI2 12

#ifdef GB_TEST_SANITIZE
#define CHI2_SAMPLES 250000 /* ASan+UBSan is ~3x slower: a weaker but still valid test */
#else
#define CHI2_SAMPLES 1000000
#endif

/* ---- direction samplers under test ---- */

typedef struct sampler_ctx {
    int kind; /* 0 cosine, 1 sphere, 2 hemisphere, 3 cone, 4 VNDF */
    float cos_max;
    float alpha;
    gb_vec3 wo;
} sampler_ctx;

static int sampler_sample(void *vctx, gb_rng *rng, gb_vec3 *w)
{
    sampler_ctx *c = vctx;
    float u0 = gb_rng_float(rng), u1 = gb_rng_float(rng);
    switch (c->kind) {
    case 0: *w = gb_sample_cosine_hemisphere(u0, u1); break;
    case 1: *w = gb_sample_uniform_sphere(u0, u1); break;
    case 2: *w = gb_sample_uniform_hemisphere(u0, u1); break;
    case 3: *w = gb_sample_uniform_cone(u0, u1, c->cos_max); break;
    default: *w = gb_ggx_sample_vndf(c->wo, c->alpha, u0, u1); break;
    }
    return 1;
}

static double sampler_pdf(void *vctx, gb_vec3 w)
{
    sampler_ctx *c = vctx;
    switch (c->kind) {
    case 0: return gb_cosine_hemisphere_pdf(w.z);
    case 1: return gb_uniform_sphere_pdf();
    case 2: return w.z >= 0.0f ? gb_uniform_hemisphere_pdf() : 0.0;
    case 3: return w.z >= c->cos_max ? gb_uniform_cone_pdf(c->cos_max) : 0.0;
    default: return gb_ggx_vndf_pdf(c->wo, w, c->alpha);
    }
}

static gb_vec3 dir_at(float theta_deg, float phi_deg)
{
    float t = theta_deg * GB_PI / 180.0f, p = phi_deg * GB_PI / 180.0f;
    return gb_v3(sinf(t) * cosf(p), sinf(t) * sinf(p), cosf(t));
}

/* 10⁶ samples and 80×160 cells are pbrt-v4's parameters. A 4-point Gauss–Legendre rule per cell
 * side integrates these smooth pdfs far below the 1/sqrt(expected) noise of a cell. The cone's
 * rim is put just inside a cell boundary (44.99°; cells are 2.25°, 45° = 20 cells): no sample
 * can then fall in a cell the pdf calls empty, and the 0.4% of one cell row that the rule counts
 * beyond the rim is far below the count noise of those cells (~350 ± 19). */
static void test_sampling_chi2_cosine_sphere_cone(void **state)
{
    (void)state;
    sampler_ctx c;
    memset(&c, 0, sizeof c);
    c.kind = 0;
    assert_true(gb_chi2_run("cosine hemisphere", sampler_sample, sampler_pdf, &c, CHI2_SAMPLES, 4, 1, NUM_CHI2));
    c.kind = 1;
    assert_true(gb_chi2_run("uniform sphere", sampler_sample, sampler_pdf, &c, CHI2_SAMPLES, 2, 2, NUM_CHI2));
    c.kind = 2;
    assert_true(gb_chi2_run("uniform hemisphere", sampler_sample, sampler_pdf, &c, CHI2_SAMPLES, 2, 3, NUM_CHI2));
    c.kind = 3;
    c.cos_max = cosf(44.99f * GB_PI / 180.0f);
    assert_true(gb_chi2_run("uniform cone 45deg", sampler_sample, sampler_pdf, &c, CHI2_SAMPLES, 2, 4, NUM_CHI2));
}

/* VNDF sampling against D_wo(m) = G1(wo) max(0, wo·m) D(m) / wo.z. α ≥ 0.1 keeps the lobe
 * (width ~α rad = 5.7°) a few cells wide; 8 Gauss points per 2.25° cell side resolve it. */
static void test_sampling_chi2_ggx_vndf(void **state)
{
    (void)state;
    static const float cfg[6][2] = {{0.1f, 30.0f}, {0.3f, 0.0f}, {0.3f, 70.0f}, {0.6f, 45.0f}, {1.0f, 85.0f},
                                    {0.5f, 89.0f}};
    for (int i = 0; i < 6; ++i) {
        char name[64];
        sampler_ctx c;
        memset(&c, 0, sizeof c);
        c.kind = 4;
        c.alpha = cfg[i][0];
        c.wo = dir_at(cfg[i][1], 30.0f);
        snprintf(name, sizeof name, "GGX VNDF alpha %.2f theta_o %.0f", cfg[i][0], cfg[i][1]);
        assert_true(gb_chi2_run(name, sampler_sample, sampler_pdf, &c, CHI2_SAMPLES, 8, 100 + (gb_u64)i, NUM_CHI2));
    }
}

/* Quadrature over the hemisphere in (cos θ, φ), midpoint rule with n×4n cells. */
typedef double (*sph_fn)(void *ctx, gb_vec3 w);
static double integrate_hemisphere(sph_fn f, void *ctx, int n)
{
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
        double z = (i + 0.5) / n, r = sqrt(fmax(0.0, 1.0 - z * z));
        for (int j = 0; j < 4 * n; ++j) {
            double phi = (j + 0.5) / (4 * n) * 2.0 * M_PI;
            sum += f(ctx, gb_v3((float)(r * cos(phi)), (float)(r * sin(phi)), (float)z));
        }
    }
    return sum * (1.0 / n) * (2.0 * M_PI / (4 * n));
}

typedef struct ggx_ctx {
    float alpha;
    gb_vec3 wo;
} ggx_ctx;
static double ggx_projected_d(void *vctx, gb_vec3 m)
{
    ggx_ctx *c = vctx;
    return gb_ggx_d(m, c->alpha) * m.z;
}
static double ggx_vndf(void *vctx, gb_vec3 m)
{
    ggx_ctx *c = vctx;
    return gb_ggx_vndf_pdf(c->wo, m, c->alpha);
}

/* ∫ D(m) cos θm dm = 1 (D is a normalised microfacet distribution) and ∫ D_wo(m) dm = 1 (G1 is
 * the Smith masking that belongs to D: the projected area of visible microfacets equals the
 * projected area of the macro surface, Heitz 2014 eq. 22). Midpoint quadrature in cos θ with
 * 800 rings resolves a lobe of width α = 0.2 (peak at cos θ = 1 over ~α²/2 = 0.02 in cos θ, 16
 * rings) to ~3e-4 (9e-5 measured with 1500 rings), hence 2e-3. */
static void test_sampling_ggx_normalised(void **state)
{
    (void)state;
    static const float alphas[4] = {0.2f, 0.4f, 0.7f, 1.0f};
    static const float thetas[4] = {0.0f, 40.0f, 75.0f, 88.0f};
    for (int i = 0; i < 4; ++i) {
        ggx_ctx c = {alphas[i], gb_v3(0.0f, 0.0f, 1.0f)};
        double d = integrate_hemisphere(ggx_projected_d, &c, 800);
        printf("alpha %.2f: int D cos = %.6f\n", alphas[i], d);
        assert_true(fabs(d - 1.0) < 2e-3);
        for (int j = 0; j < 4; ++j) {
            c.wo = dir_at(thetas[j], 10.0f);
            double v = integrate_hemisphere(ggx_vndf, &c, 800);
            printf("alpha %.2f theta_o %.0f: int D_wo = %.6f\n", alphas[i], thetas[j], v);
            assert_true(fabs(v - 1.0) < 2e-3);
        }
    }
    /* G2 ≤ min(G1(o), G1(i)) and G2 = G1 at normal incidence of the other direction. */
    for (int i = 0; i < 100; ++i) {
        gb_vec3 a = dir_at(0.89f * i, 3.0f * i), b = dir_at(0.5f * i, -7.0f * i);
        float al = 0.05f + 0.0095f * i;
        float g2 = gb_ggx_g2(a, b, al);
        assert_true(g2 <= fminf(gb_ggx_g1(a, al), gb_ggx_g1(b, al)) + 1e-6f);
        assert_true(fabsf(gb_ggx_g2(a, gb_v3(0, 0, 1), al) - gb_ggx_g1(a, al)) < 1e-6f);
    }
}

/* Exact dielectric Fresnel: F(0°) = ((n−1)/(n+1))² (to float rounding, 1e-6); total internal
 * reflection beyond the critical angle from inside; F = 1 at grazing; reciprocity of the
 * interface F(θi, η) = F(θt, 1/η) (Snell pairs; tolerance below);
 * refraction obeys Snell's law (1e-5 for float). */
static void test_sampling_fresnel(void **state)
{
    (void)state;
    static const float iors[4] = {1.33f, 1.5f, 1.9f, 2.4f};
    float worst_recip = 0.0f;
    for (int k = 0; k < 4; ++k) {
        float n = iors[k];
        float r0 = ((n - 1.0f) / (n + 1.0f)) * ((n - 1.0f) / (n + 1.0f));
        assert_true(fabsf(gb_fresnel_dielectric(1.0f, n) - r0) < 1e-6f);
        assert_true(fabsf(gb_fresnel_dielectric(-1.0f, n) - r0) < 1e-6f);
        assert_true(fabsf(gb_f0_from_ior(n) - r0) < 1e-7f);
        assert_true(gb_fresnel_dielectric(0.0f, n) == 1.0f);
        float cos_crit = sqrtf(1.0f - 1.0f / (n * n));
        assert_true(gb_fresnel_dielectric(-(cos_crit - 1e-3f), n) == 1.0f);
        assert_true(gb_fresnel_dielectric(-(cos_crit + 1e-3f), n) < 1.0f);
        for (int i = 1; i < 90; ++i) {
            float ti = (float)i * GB_PI / 180.0f;
            float st = sinf(ti) / n, ct = sqrtf(1.0f - st * st);
            float fa = gb_fresnel_dielectric(cosf(ti), n), fb = gb_fresnel_dielectric(-ct, n);
            if (fabsf(fa - fb) > worst_recip)
                worst_recip = fabsf(fa - fb);
            assert_true(fa >= 0.0f && fa <= 1.0f);
            gb_vec3 wt = gb_v3(0, 0, 0), w = gb_v3(sinf(ti), 0.0f, cosf(ti));
            assert_true(gb_refract(w, gb_v3(0, 0, 1), n, &wt));
            assert_true(wt.z < 0.0f && wt.x < 0.0f);
            assert_true(fabsf(-wt.x * n - w.x) < 1e-5f);
            assert_true(fabsf(gb_vec3_length(wt) - 1.0f) < 1e-5f);
        }
    }
    /* Up to 89°, where dF/dcos θ reaches ~-20 and the float Snell pair (cos θt, rounded to
     * 6e-8) moves F by up to ~1e-6 per ulp, amplified near grazing: 1e-4. */
    printf("Fresnel reciprocity: worst |F(i, eta) - F(t, 1/eta)| = %.2e\n", worst_recip);
    assert_true(worst_recip < 1e-4f);
    /* Schlick: F0 at normal incidence, 1 at grazing, monotone in between. */
    assert_true(gb_fresnel_schlick(0.04f, 1.0f, 1.0f) == 0.04f);
    assert_true(gb_fresnel_schlick(0.04f, 1.0f, 0.0f) == 1.0f);
    for (int i = 1; i <= 100; ++i)
        assert_true(gb_fresnel_schlick(0.04f, 1.0f, i / 100.0f) <= gb_fresnel_schlick(0.04f, 1.0f, (i - 1) / 100.0f));
}

/* MIS: w(a, b) + w(b, a) = 1 (to float rounding), a delta strategy (infinite pdf) gets 1, a
 * strategy with pdf 0 gets 0, and huge pdfs do not overflow. */
static void test_sampling_mis(void **state)
{
    (void)state;
    for (int i = 1; i < 200; ++i) {
        float a = 0.01f * (float)i * (float)i, b = 30.0f / (float)i;
        assert_true(fabsf(gb_mis_power(a, b) + gb_mis_power(b, a) - 1.0f) < 1e-6f);
        assert_true(fabsf(gb_mis_balance(a, b) + gb_mis_balance(b, a) - 1.0f) < 1e-6f);
    }
    assert_true(gb_mis_power(INFINITY, 3.0f) == 1.0f);
    assert_true(gb_mis_power(0.0f, 3.0f) == 0.0f);
    assert_true(gb_mis_balance(0.0f, 0.0f) == 0.0f);
    assert_true(fabsf(gb_mis_power(1e30f, 1e30f) - 0.5f) < 1e-6f);
}

/* Octahedral packing error bound. Let u' be the rounded octahedral coordinates, |u' − u|∞ ≤ h/2
 * with h = 1/32767 (nearest rounding; "precise" rounding picks the best of the four neighbours,
 * which is never worse). The unnormalised decode v(u) = (u, 1 − |u|₁) (folded below) is
 * piecewise linear with |dv| ≤ sqrt(dx² + dy² + (|dx| + |dy|)²) ≤ sqrt(1.5)·h, and |v|₂ ≥
 * |v|₁/sqrt(3) = 1/sqrt(3). The angle between normalised directions is at most the path length
 * |dv|/|v|, so θ ≤ sqrt(1.5)·sqrt(3)·h = 2.1213/32767 = 6.47e-5 rad. Float decoding adds ~1e-7;
 * the test allows 6.6e-5. */
static void test_sampling_octahedral(void **state)
{
    (void)state;
    const double bound = sqrt(4.5) / 32767.0 + 1.5e-6;
    static const float axes[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int i = 0; i < 6; ++i) {
        gb_vec3 a = gb_v3(axes[i][0], axes[i][1], axes[i][2]);
        gb_vec3 d = gb_oct_decode(gb_oct_encode(a));
        assert_true(d.x == a.x && d.y == a.y && d.z == a.z);
    }
    gb_rng rng = gb_rng_init(7, 7, 7);
    double worst = 0.0, worst_fast = 0.0;
    for (int i = 0; i < 1000000; ++i) {
        gb_vec3 n = gb_sample_uniform_sphere(gb_rng_float(&rng), gb_rng_float(&rng));
        if (i < 1000) /* also the folds and the seams: z = 0, x = 0, y = 0 */
            n = gb_vec3_normalize(gb_v3(i % 3 == 0 ? 0.0f : n.x, i % 3 == 1 ? 0.0f : n.y, i % 3 == 2 ? 0.0f : n.z));
        gb_u32 bits = gb_oct_encode(n);
        gb_vec3 d = gb_oct_decode(bits);
        double dx = d.x, dy = d.y, dz = d.z, nx = n.x, ny = n.y, nz = n.z;
        double cx = dy * nz - dz * ny, cy = dz * nx - dx * nz, cz = dx * ny - dy * nx;
        double ang = atan2(sqrt(cx * cx + cy * cy + cz * cz), dx * nx + dy * ny + dz * nz);
        if (ang > worst)
            worst = ang;
        /* The fast encoder (plain nearest rounding) is held to the same bound, which the
         * derivation above gives for nearest rounding. */
        gb_vec3 df = gb_oct_decode(gb_oct_encode_fast(n));
        double fx = df.x, fy = df.y, fz = df.z;
        double ex = fy * nz - fz * ny, ey = fz * nx - fx * nz, ez = fx * ny - fy * nx;
        double angf = atan2(sqrt(ex * ex + ey * ey + ez * ez), fx * nx + fy * ny + fz * nz);
        if (angf > worst_fast)
            worst_fast = angf;
        assert_true(fabs(sqrt(dx * dx + dy * dy + dz * dz) - 1.0) < 1e-6);
        /* Decoded directions are fixed points (codes on the square's outer edge are many-to-one,
         * so compare directions, not codes). */
        gb_vec3 d2 = gb_oct_decode(gb_oct_encode(d));
        assert_true(d2.x == d.x && d2.y == d.y && d2.z == d.z);
    }
    printf("octahedral 2x16: worst angular error %.3e rad, fast encoder %.3e (bound %.3e)\n", worst, worst_fast,
           bound);
    assert_true(worst < bound);
    assert_true(worst_fast < bound);
    /* Packing layout: u in bits 0-15, v in bits 16-31, two's complement snorm. */
    assert_true(gb_oct_encode(gb_v3(1, 0, 0)) == 32767u);
    assert_true(gb_oct_encode(gb_v3(0, 1, 0)) == (32767u << 16));
    assert_true(gb_oct_encode(gb_v3(-1, 0, 0)) == 0x8001u);
}

/* Triangle sampling: chi² over a 32×32 grid of the (b0, b1) square, where cells below the
 * diagonal have area 1/32², cells on it exactly half that (the diagonal passes through their
 * corners), and cells above it none; plus the Dirichlet(1,1,1) moments E[b] = 1/3, E[b²] = 1/6
 * within 5 standard errors (sd of b is 0.236, of b² 0.2, over 10⁶ samples). */
static void test_sampling_triangle_uniform(void **state)
{
    (void)state;
    enum { G = 32, N = 1000000 };
    static double obs[G][G];
    memset(obs, 0, sizeof obs);
    gb_rng rng = gb_rng_init(11, 0, 0);
    double m[3] = {0, 0, 0}, m2[3] = {0, 0, 0};
    for (int i = 0; i < N; ++i) {
        gb_vec3 b = gb_sample_triangle(gb_rng_float(&rng), gb_rng_float(&rng));
        assert_true(b.x >= 0.0f && b.y >= 0.0f && b.z >= -1e-7f);
        int i0 = (int)(b.x * G), i1 = (int)(b.y * G);
        i0 = i0 >= G ? G - 1 : i0;
        i1 = i1 >= G ? G - 1 : i1;
        obs[i0][i1] += 1.0;
        m[0] += b.x;
        m[1] += b.y;
        m[2] += b.z;
        m2[0] += (double)b.x * b.x;
        m2[1] += (double)b.y * b.y;
        m2[2] += (double)b.z * b.z;
    }
    double chsq = 0.0;
    int dof = -1;
    for (int i = 0; i < G; ++i)
        for (int j = 0; j < G; ++j) {
            double e = i + j < G - 1 ? 2.0 * N / (G * G) : i + j == G - 1 ? 1.0 * N / (G * G) : 0.0;
            if (e == 0.0) {
                assert_true(obs[i][j] == 0.0);
                continue;
            }
            chsq += (obs[i][j] - e) * (obs[i][j] - e) / e;
            ++dof;
        }
    double p = 1.0 - chi2_gammp(dof / 2.0, chsq / 2.0);
    double alpha = 1.0 - pow(1.0 - GB_CHI2_SIGNIFICANCE, 1.0 / NUM_CHI2);
    printf("triangle chi2 %.1f dof %d p %.4f\n", chsq, dof, p);
    assert_true(p > alpha);
    for (int k = 0; k < 3; ++k) {
        assert_true(fabs(m[k] / N - 1.0 / 3.0) < 5.0 * 0.236 / sqrt(N));
        assert_true(fabs(m2[k] / N - 1.0 / 6.0) < 5.0 * 0.2 / sqrt(N));
    }
}

/* The pixel jitter (gb_pixel_jitter): for several pixels and seeds, every aligned block of 2^m
 * samples (m = 2, 4, 6, 8) puts exactly one point into each elementary interval 2^-a × 2^-(m-a)
 * of the pixel (the (0, m, 2)-net property that makes it stratified); and across pixels a
 * sample is uniform over the pixel (chi² on a 16×16 grid; one index is enough: with a pixel's
 * scramble fixed, the grid cells of any other index are a permutation of these). */
static void test_sampling_pixel_jitter(void **state)
{
    (void)state;
    static unsigned char cell[256];
    for (gb_u32 pixel = 0; pixel < 40; pixel++)
        for (int m = 2; m <= 8; m += 2) {
            gb_u32 n = 1u << m;
            for (gb_u32 block = 0; block < 3; block++)
                for (int a = 0; a <= m; a++) {
                    memset(cell, 0, sizeof cell);
                    for (gb_u32 i = 0; i < n; i++) {
                        float x, y;
                        gb_pixel_jitter(7 + pixel % 3, pixel, block * n + i, &x, &y);
                        assert_true(x >= 0.0f && x < 1.0f && y >= 0.0f && y < 1.0f);
                        int c = (int)(x * (float)(1 << a)) * (1 << (m - a)) + (int)(y * (float)(1 << (m - a)));
                        cell[c]++;
                    }
                    for (gb_u32 c = 0; c < n; c++)
                        if (cell[c] != 1)
                            fail_msg("pixel %u, block %u of 2^%d samples, intervals 2^-%d x 2^-%d: cell %u holds %d",
                                     pixel, block, m, a, m - a, c, cell[c]);
                }
        }
    enum { G = 16, N = 256000 };
    static double obs[G * G];
    memset(obs, 0, sizeof obs);
    for (gb_u32 p = 0; p < N; p++) {
        float x, y;
        gb_pixel_jitter(3, p, 5, &x, &y);
        obs[(int)(x * G) * G + (int)(y * G)] += 1.0;
    }
    double chsq = 0.0, e = (double)N / (G * G);
    for (int c = 0; c < G * G; c++)
        chsq += (obs[c] - e) * (obs[c] - e) / e;
    double p = 1.0 - chi2_gammp((G * G - 1) / 2.0, chsq / 2.0);
    double alpha = 1.0 - pow(1.0 - GB_CHI2_SIGNIFICANCE, 1.0 / NUM_CHI2);
    printf("pixel jitter over %d pixels: chi2 %.1f dof %d p %.4f\n", N, chsq, G * G - 1, p);
    assert_true(p > alpha);
}

/* Cosine hemisphere never returns z < 0 and its pdf integrates to 1 on the hemisphere; the
 * other samplers return unit vectors (float rounding: 1e-6). */
static void test_sampling_unit_vectors(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(3, 3, 3);
    for (int i = 0; i < 100000; ++i) {
        float u0 = gb_rng_float(&rng), u1 = gb_rng_float(&rng);
        gb_vec3 v[5] = {gb_sample_cosine_hemisphere(u0, u1), gb_sample_uniform_sphere(u0, u1),
                        gb_sample_uniform_hemisphere(u0, u1), gb_sample_uniform_cone(u0, u1, 0.3f),
                        gb_ggx_sample_vndf(gb_v3(0.6f, 0.0f, 0.8f), 0.01f + u0, u1, u0)};
        for (int k = 0; k < 5; ++k)
            assert_true(fabsf(gb_vec3_length(v[k]) - 1.0f) < 1e-6f);
        assert_true(v[0].z >= 0.0f && v[2].z > 0.0f && v[3].z >= 0.3f - 1e-6f && v[4].z >= 0.0f);
    }
    assert_true(gb_uniform_cone_pdf(1.0f) == 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sampling_chi2_cosine_sphere_cone),
        cmocka_unit_test(test_sampling_chi2_ggx_vndf),
        cmocka_unit_test(test_sampling_ggx_normalised),
        cmocka_unit_test(test_sampling_fresnel),
        cmocka_unit_test(test_sampling_mis),
        cmocka_unit_test(test_sampling_octahedral),
        cmocka_unit_test(test_sampling_triangle_uniform),
        cmocka_unit_test(test_sampling_pixel_jitter),
        cmocka_unit_test(test_sampling_unit_vectors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

#endif /* GB_CHI2_ONLY */
