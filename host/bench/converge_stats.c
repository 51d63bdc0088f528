/* SPDX-License-Identifier: MIT */
/* gbgi bench converge, the statistics: error against time over the seeds, bias² and variance,
 * the equal-error targets and the equal-time pair. */
#include <math.h>
#include <string.h>

#include "bench/converge_internal.h"
#include "image/metrics.h"

static const uint32_t target_spp[NUM_TARGETS] = {16, 64, 256};

/* Per-pixel relMSE of the mean image, bias² and variance (relMSE units) over the seeds. */
void gb_converge_finish_point(point *p, const float *ref, size_t n, double ref_noise, float *scratch, int w,
                              int h)
{
    int K = p->done;
    if (K == 0)
        return;
    double s = 0, s2 = 0, r = 0, r2 = 0, b = 0, cp = 0;
    p->rel_min = INFINITY;
    p->rel_max = 0.0;
    for (int k = 0; k < K; k++) {
        s += p->sec[k];
        b += p->build[k];
        cp += p->cpu[k];
        r += p->rel[k];
        r2 += p->rel[k] * p->rel[k];
        s2 += p->rmse[k];
        if (p->rel[k] < p->rel_min)
            p->rel_min = p->rel[k];
        if (p->rel[k] > p->rel_max)
            p->rel_max = p->rel[k];
    }
    p->sec_mean = s / K;
    p->build_mean = b / K;
    p->cpu_mean = cp / K;
    p->rel_mean = r / K;
    p->rel_std = K > 1 ? sqrt(fmax(0.0, (r2 - K * p->rel_mean * p->rel_mean) / (K - 1))) : 0.0;
    p->rmse_mean = s2 / K;
    double q = 0;
    for (int k = 0; k < K; k++)
        q += (p->rmse[k] - p->rmse_mean) * (p->rmse[k] - p->rmse_mean);
    p->rmse_std = K > 1 ? sqrt(q / (K - 1)) : 0.0;
    for (size_t i = 0; i < n; i++)
        scratch[i] = (float)(p->sum[i] / K);
    gb_metrics m;
    gb_metrics_compute(scratch, ref, w, h, &m);
    p->rel_of_mean = m.relmse;
    /* E[relMSE(x_k)] = bias² + var, E[relMSE(mean)] = bias² + var/K (+ the reference's noise in
     * both, removed from bias²). */
    if (K > 1) {
        p->variance = fmax(0.0, (p->rel_mean - p->rel_of_mean) * K / (K - 1));
        p->bias2 = fmax(0.0, p->rel_of_mean - p->variance / K - ref_noise);
    } else {
        p->variance = p->rel_mean;
        p->bias2 = 0.0;
    }
    p->bias_share = p->rel_mean > 0 ? p->bias2 / p->rel_mean : 0.0;
}

static double lerp_log(double x0, double y0, double x1, double y1, double x)
{
    /* y at x on the line through (log x0, log y0), (log x1, log y1). */
    double lx0 = log(x0), lx1 = log(x1);
    if (lx1 == lx0)
        return y0;
    double t = (log(x) - lx0) / (lx1 - lx0);
    return exp(log(y0) + t * (log(y1) - log(y0)));
}

/* Time at which a mean curve (t[i], e[i]) reaches error target; clock 0: wall, 1: wall without
 * the kernel build, 2: CPU time. */
static double time_at_error(const point *p, int nb, double target, double bias_floor, const char **status,
                            int clock)
{
    double t[MAX_BUDGETS], e[MAX_BUDGETS];
    int m = 0;
    for (int i = 0; i < nb; i++) {
        if (!p[i].done || !(p[i].rel_mean > 0))
            continue;
        t[m] = clock == 2 ? p[i].cpu_mean : p[i].sec_mean - (clock == 1 ? p[i].build_mean : 0.0);
        if (t[m] <= 0)
            t[m] = 1e-9;
        e[m] = p[i].rel_mean;
        m++;
    }
    if (m == 0) {
        *status = "never";
        return -1.0;
    }
    if (e[0] <= target) {
        *status = "at_most";
        return t[0];
    }
    for (int i = 1; i < m; i++)
        if (e[i] <= target) {
            *status = "reached";
            return lerp_log(e[i - 1], t[i - 1], e[i], t[i], target);
        }
    if (m >= 2 && bias_floor < target) {
        double slope = (log(e[m - 1]) - log(e[m - 2])) / (log(t[m - 1]) - log(t[m - 2]));
        if (isfinite(slope) && slope < -0.3) {
            *status = "extrapolated";
            return t[m - 1] * pow(target / e[m - 1], 1.0 / slope);
        }
    }
    *status = "never";
    return -1.0;
}

void gb_converge_compute_targets(bench_result *r, const uint32_t *budgets)
{
    int nb = r->nb;
    int last_pt = -1, last_gb = -1;
    for (int i = 0; i < nb; i++) {
        if (r->pt[i].done)
            last_pt = i;
        if (r->gb[i].done)
            last_gb = i;
    }
    for (int k = 0; k < NUM_TARGETS; k++) {
        target_result *T = &r->targets[k];
        memset(T, 0, sizeof *T);
        T->spp = target_spp[k];
        T->t_gbgi = T->t_gbgi_nobuild = -1.0;
        T->ratio = T->ratio_nobuild = T->ratio_cpu = -1.0;
        T->t_gbgi_cpu = -1.0;
        T->status = "never";
        if (last_pt < 0)
            continue;
        int at = -1;
        for (int i = 0; i <= last_pt; i++)
            if (budgets[i] == T->spp && r->pt[i].done)
                at = i;
        if (at >= 0) {
            T->err = r->pt[at].rel_mean;
            T->t_pt = T->t_pt_nobuild = r->pt[at].sec_mean;
            T->t_pt_cpu = r->pt[at].cpu_mean;
        } else {
            /* pt is unbiased: its error falls as 1/spp and its render time grows as spp. */
            const point *p = &r->pt[last_pt];
            double f = (double)T->spp / budgets[last_pt];
            T->pt_extrapolated = 1;
            T->err = p->rel_mean / f;
            T->t_pt = T->t_pt_nobuild = r->setup_seconds + (p->sec_mean - r->setup_seconds) * f;
            T->t_pt_cpu = r->setup_cpu + (p->cpu_mean - r->setup_cpu) * f;
        }
        double floor = last_gb >= 0 ? r->gb[last_gb].bias2 : 0.0;
        T->t_gbgi = time_at_error(r->gb, nb, T->err, floor, &T->status, 0);
        const char *s2;
        T->t_gbgi_nobuild = time_at_error(r->gb, nb, T->err, floor, &s2, 1);
        T->t_gbgi_cpu = time_at_error(r->gb, nb, T->err, floor, &s2, 2);
        if (T->t_gbgi_cpu > 0 && T->t_pt_cpu > 0)
            T->ratio_cpu = T->t_gbgi_cpu / T->t_pt_cpu;
        if (T->t_gbgi > 0 && T->t_pt > 0)
            T->ratio = T->t_gbgi / T->t_pt;
        if (T->t_gbgi_nobuild > 0 && T->t_pt > 0)
            T->ratio_nobuild = T->t_gbgi_nobuild / T->t_pt_nobuild;
    }
    /* Equal-time pair: the gbgi budget nearest (in log time) to pt's 64-spp time, and the pt
     * budget nearest to that gbgi render's time. */
    r->eq_gb = r->eq_pt = -1;
    double tt = r->targets[1].t_pt;
    double best = INFINITY;
    for (int i = 0; i < nb; i++)
        if (r->gb[i].done && fabs(log(r->gb[i].sec_mean / tt)) < best) {
            best = fabs(log(r->gb[i].sec_mean / tt));
            r->eq_gb = i;
        }
    if (r->eq_gb >= 0) {
        best = INFINITY;
        for (int i = 0; i < nb; i++)
            if (r->pt[i].done && fabs(log(r->pt[i].sec_mean / r->gb[r->eq_gb].sec_mean)) < best) {
                best = fabs(log(r->pt[i].sec_mean / r->gb[r->eq_gb].sec_mean));
                r->eq_pt = i;
            }
    }
}
