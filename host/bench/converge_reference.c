/* SPDX-License-Identifier: MIT */
/* gbgi bench converge --make-reference: the pt reference in independent parts and its noise. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "bench/converge_internal.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
#include "core/progress.h"
#include "image/exr.h"

gb_status gb_converge_make_reference(const bench_args *a)
{
    bench_ctx c;
    gb_status st = gb_converge_ctx_open(&c, a, a->scene);
    if (st)
        return st;
    if ((st = gb_file_check_writable(a->make_ref))) {
        gb_converge_ctx_free(&c);
        return st;
    }
    int w = c.o.width, h = c.o.height, P = (int)a->ref_parts;
    size_t n = (size_t)w * h * 3;
    uint32_t part_spp = (uint32_t)(a->ref_spp / P);
    float *img = gb_malloc_array(n, sizeof(float));
    double *sum = gb_calloc(n, sizeof(double)), *sq = gb_calloc(n, sizeof(double));
    if (!img || !sum || !sq) {
        st = gb_errorf(GB_NOMEM, "out of memory for the reference parts");
        goto done;
    }
    double t0 = gb_time_now();
    for (int p = 0; p < P; p++) {
        char part[4096];
        snprintf(part, sizeof part, "%s.part%d.exr", a->make_ref, p);
        int pw = 0, ph = 0;
        float *prev = NULL;
        gb_exr_attr_value spp_attr;
        int reuse = 0;
        if (access(part, R_OK) == 0 && gb_exr_read_attr(part, "gbgi:spp", &spp_attr) == GB_OK &&
            spp_attr.type == GB_ATTR_INT && (uint32_t)spp_attr.i == part_spp &&
            gb_exr_read(part, &pw, &ph, &prev) == GB_OK) {
            if (pw == w && ph == h) {
                memcpy(img, prev, n * sizeof(float));
                reuse = 1;
            }
            gb_free(prev);
        }
        if (!reuse) {
            double sec, rsec, bsec;
            if (!a->quiet)
                fprintf(stderr, "[reference] %s: part %d/%d, %u spp, seed %u, %.0f s so far\n", c.scene->path, p + 1, P,
                        part_spp, (unsigned)(a->ref_seed + (unsigned)p), gb_time_now() - t0);
            if ((st = gb_converge_render_one(&c, 0, part_spp, a->ref_seed + (uint64_t)p, img, &sec, &rsec, &bsec, NULL,
                                             NULL)))
                goto done;
            gb_exr_attr attrs[] = {{"gbgi:integrator", GB_ATTR_STRING, "pt", 0, 0.0f},
                                   {"gbgi:spp", GB_ATTR_INT, NULL, (int)part_spp, 0.0f},
                                   {"gbgi:seconds", GB_ATTR_FLOAT, NULL, 0, (float)sec}};
            if ((st = gb_exr_write(part, w, h, img, attrs, 3)))
                goto done;
        }
        for (size_t i = 0; i < n; i++) {
            sum[i] += img[i];
            sq[i] += (double)img[i] * img[i];
        }
    }
    /* Noise of the mean image m in relMSE units: per value, the variance of the mean is
     * Σ(x_i − m)² / (P(P − 1)), weighted as relMSE weights errors (DESIGN §2). */
    double noise = 0.0;
    for (size_t i = 0; i < n; i++) {
        double m = sum[i] / P;
        double ss = sq[i] - (double)P * m * m;
        if (ss < 0.0)
            ss = 0.0;
        img[i] = (float)m;
        noise += ss / ((double)P * (P - 1)) / (m * m + 0.01);
    }
    noise /= (double)n;
    long bad = 0;
    for (size_t i = 0; i < n; i++)
        bad += !isfinite(img[i]) || fabsf(img[i]) > 1e20f;
    if (bad)
        gb_warnf("%s: the reference has %ld non-finite or absurd values: the benchmark will refuse it", a->make_ref,
                 bad);
    gb_exr_attr attrs[] = {{"gbgi:integrator", GB_ATTR_STRING, "pt", 0, 0.0f},
                           {"gbgi:scene", GB_ATTR_STRING, c.scene->path, 0, 0.0f},
                           {"gbgi:spp", GB_ATTR_INT, NULL, (int)(part_spp * (uint32_t)P), 0.0f},
                           {"gbgi:ref_parts", GB_ATTR_INT, NULL, P, 0.0f},
                           {"gbgi:ref_noise_relmse", GB_ATTR_FLOAT, NULL, 0, (float)noise},
                           {"gbgi:max_depth", GB_ATTR_INT, NULL, c.o.max_depth, 0.0f}};
    if ((st = gb_exr_write(a->make_ref, w, h, img, attrs, 6)))
        goto done;
    for (int p = 0; p < P; p++) {
        char part[4096];
        snprintf(part, sizeof part, "%s.part%d.exr", a->make_ref, p);
        remove(part);
    }
    printf("reference %s: %dx%d, %u spp in %d parts, %.1f s, noise relMSE %.3e\n", a->make_ref, w, h,
           part_spp * (uint32_t)P, P, gb_time_now() - t0, noise);
done:
    gb_free(img);
    gb_free(sum);
    gb_free(sq);
    gb_converge_ctx_free(&c);
    return st;
}
