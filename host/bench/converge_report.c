/* SPDX-License-Identifier: MIT */
/* gbgi bench converge, the report of one scene: the JSON, the CSV, the plot and the table. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "bench/converge_internal.h"
#include "cli/args.h"
#include "core/file.h"
#include "core/log.h"

static void json_num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "%.6g", v);
    else
        fputs("null", f);
}

static void json_points(FILE *f, const char *name, const point *p, const uint32_t *budgets, int nb)
{
    fprintf(f, "    \"%s\": [", name);
    int first = 1;
    for (int i = 0; i < nb; i++) {
        if (!p[i].done)
            continue;
        fprintf(f, "%s\n      {\"spp\": %u, \"seeds\": %d, \"seconds\": ", first ? "" : ",", budgets[i], p[i].done);
        json_num(f, p[i].sec_mean);
        fprintf(f, ", \"build_seconds\": ");
        json_num(f, p[i].build_mean);
        fprintf(f, ", \"cpu_seconds\": ");
        json_num(f, p[i].cpu_mean);
        fprintf(f, ", \"relmse\": ");
        json_num(f, p[i].rel_mean);
        fprintf(f, ", \"relmse_std\": ");
        json_num(f, p[i].rel_std);
        fprintf(f, ", \"relmse_min\": ");
        json_num(f, p[i].rel_min);
        fprintf(f, ", \"relmse_max\": ");
        json_num(f, p[i].rel_max);
        fprintf(f, ", \"rmse\": ");
        json_num(f, p[i].rmse_mean);
        fprintf(f, ", \"rmse_std\": ");
        json_num(f, p[i].rmse_std);
        fprintf(f, ", \"relmse_of_mean\": ");
        json_num(f, p[i].rel_of_mean);
        fprintf(f, ", \"bias2\": ");
        json_num(f, p[i].bias2);
        fprintf(f, ", \"variance\": ");
        json_num(f, p[i].variance);
        fprintf(f, ", \"bias_share\": ");
        json_num(f, p[i].bias_share);
        fprintf(f, "}");
        first = 0;
    }
    fprintf(f, "\n    ]");
}

gb_status gb_converge_write_json(const char *path, const bench_result *r, const bench_args *a, const char *ref)
{
    char tmp[4096];
    FILE *f = NULL;
    gb_status st = gb_file_create_tmp(path, tmp, sizeof tmp, &f);
    if (st)
        return st;
    fprintf(f, "{\n  \"scene\": ");
    gb_json_string(f, r->name);
    fprintf(f, ",\n  \"reference\": ");
    gb_json_string(f, ref);
    fprintf(f, ",\n  \"width\": %d, \"height\": %d, \"seeds\": %d,\n  \"budgets\": [", r->width, r->height, a->seeds);
    for (int i = 0; i < r->nb; i++)
        fprintf(f, "%s%u", i ? ", " : "", a->budgets[i]);
    fprintf(f, "],\n  \"reference_noise_relmse\": ");
    json_num(f, r->ref_noise);
    fprintf(f, ", \"reference_spp\": ");
    json_num(f, r->ref_spp);
    fprintf(f, ",\n  \"setup_seconds\": ");
    json_num(f, r->setup_seconds);
    fprintf(f, ", \"build_seconds_cold\": ");
    json_num(f, r->build_cold);
    fprintf(f, ", \"build_seconds_warm\": ");
    json_num(f, r->build_warm);
    fprintf(f, ",\n  \"device\": ");
    gb_json_string(f, r->device);
    if (a->g.voxel_px > 0.0f)
        fprintf(f, ",\n  \"gbgi_options\": {\"voxel_px\": %g", a->g.voxel_px);
    else
        fprintf(f, ",\n  \"gbgi_options\": {\"voxel_px\": \"auto\"");
    fprintf(f, ", \"gather\": %u, \"near_specular\": %g, \"round_spp\": %u, "
               "\"rr_depth\": %u, \"aa\": %u, \"emit_rays\": %u, \"voxel_filter\": \"%s\", \"voxel_refine\": %u, \"sharp_indirect\": %s, \"no_indirect_ring\": %s, \"progressive\": %s, \"graph_host\": %s},\n",
            a->g.gather, a->g.near_specular, a->g.round_spp, a->g.rr_depth, a->g.aa,
            a->emit_rays ? (unsigned)a->emit_rays : GB_GBGI_EMIT_RAYS, a->g.box_filter ? "box" : "tent", a->g.refine, a->g.sharp_indirect ? "true" : "false",
            a->g.no_ring ? "true" : "false", a->g.progressive ? "true" : "false", a->g.host_only ? "true" : "false");
    fprintf(f, "  \"runs\": {\n");
    json_points(f, "pt", r->pt, a->budgets, r->nb);
    fprintf(f, ",\n");
    json_points(f, "gbgi", r->gb, a->budgets, r->nb);
    fprintf(f, "\n  },\n  \"targets\": [");
    for (int k = 0; k < NUM_TARGETS; k++) {
        const target_result *T = &r->targets[k];
        fprintf(f, "%s\n    {\"pt_spp\": %u, \"pt_extrapolated\": %s, \"relmse\": ", k ? "," : "", T->spp,
                T->pt_extrapolated ? "true" : "false");
        json_num(f, T->err);
        fprintf(f, ", \"t_pt\": ");
        json_num(f, T->t_pt);
        fprintf(f, ", \"t_gbgi\": ");
        json_num(f, T->t_gbgi > 0 ? T->t_gbgi : NAN);
        fprintf(f, ", \"status\": \"%s\", \"ratio\": ", T->status);
        json_num(f, T->ratio > 0 ? T->ratio : NAN);
        fprintf(f, ", \"ratio_excluding_build\": ");
        json_num(f, T->ratio_nobuild > 0 ? T->ratio_nobuild : NAN);
        fprintf(f, ", \"t_pt_cpu\": ");
        json_num(f, T->t_pt_cpu);
        fprintf(f, ", \"t_gbgi_cpu\": ");
        json_num(f, T->t_gbgi_cpu > 0 ? T->t_gbgi_cpu : NAN);
        fprintf(f, ", \"ratio_cpu\": ");
        json_num(f, T->ratio_cpu > 0 ? T->ratio_cpu : NAN);
        fprintf(f, "}");
    }
    fprintf(f, "\n  ],\n  \"equal_time\": {");
    if (r->eq_gb >= 0) {
        fprintf(f, "\"gbgi_spp\": %u, \"gbgi_seconds\": ", a->budgets[r->eq_gb]);
        json_num(f, r->gb[r->eq_gb].sec_mean);
        fprintf(f, ", \"gbgi_relmse\": ");
        json_num(f, r->gb[r->eq_gb].rel_mean);
        fprintf(f, ", \"gbgi_bias2\": ");
        json_num(f, r->gb[r->eq_gb].bias2);
        fprintf(f, ", \"gbgi_bias_share\": ");
        json_num(f, r->gb[r->eq_gb].bias_share);
        if (r->eq_pt >= 0) {
            fprintf(f, ", \"pt_spp\": %u, \"pt_seconds\": ", a->budgets[r->eq_pt]);
            json_num(f, r->pt[r->eq_pt].sec_mean);
            fprintf(f, ", \"pt_relmse\": ");
            json_num(f, r->pt[r->eq_pt].rel_mean);
        }
    }
    fprintf(f, "}\n}\n");
    return gb_file_close_commit(f, tmp, path);
}

gb_status gb_converge_write_csv(const char *path, const bench_result *r, const uint32_t *budgets)
{
    char tmp[4096];
    FILE *f = NULL;
    gb_status st = gb_file_create_tmp(path, tmp, sizeof tmp, &f);
    if (st)
        return st;
    fprintf(f, "scene,method,spp,seed,seconds,render_seconds,build_seconds,relmse,rmse,cpu_seconds\n");
    for (int m = 0; m < 2; m++) {
        const point *p = m ? r->gb : r->pt;
        for (int i = 0; i < r->nb; i++)
            for (int k = 0; k < p[i].done; k++)
                fprintf(f, "%s,%s,%u,%d,%.6f,%.6f,%.6f,%.6e,%.6e,%.6f\n", r->name, m ? "gbgi" : "pt", budgets[i], k,
                        p[i].sec[k], p[i].rsec[k], p[i].build[k], p[i].rel[k], p[i].rmse[k], p[i].cpu[k]);
    }
    /* The reference's own noise, so that plots can draw its floor. */
    fprintf(f, "%s,reference_noise,0,0,0,0,0,%.6e,0,0\n", r->name, r->ref_noise);
    return gb_file_close_commit(f, tmp, path);
}

/* Quotes a path for /bin/sh. */
static int sh_quote(char *out, size_t size, const char *s)
{
    size_t j = 0;
    if (j + 1 >= size)
        return 0;
    out[j++] = '\'';
    for (; *s; s++) {
        if (*s == '\'') {
            if (j + 4 >= size)
                return 0;
            memcpy(out + j, "'\\''", 4);
            j += 4;
        } else {
            if (j + 1 >= size)
                return 0;
            out[j++] = *s;
        }
    }
    if (j + 2 > size)
        return 0;
    out[j++] = '\'';
    out[j] = 0;
    return 1;
}

/* Runs tools/plot_converge.py; a missing Python or matplotlib is a warning, not a failure. */
void gb_converge_run_plot(const char *csv, const char *png)
{
    char qc[4200], qp[4200], qs[4200], cmd[13000];
    if (!sh_quote(qc, sizeof qc, csv) || !sh_quote(qp, sizeof qp, png) ||
        !sh_quote(qs, sizeof qs, GB_SOURCE_DIR "/tools/plot_converge.py")) {
        gb_warnf("plot skipped: path too long");
        return;
    }
    snprintf(cmd, sizeof cmd, "python3 %s %s -o %s", qs, qc, qp);
    int rc = system(cmd);
    if (rc == -1 || !WIFEXITED(rc) || WEXITSTATUS(rc) != 0)
        gb_warnf("plot %s skipped: '%s' failed (needs python3 and matplotlib: pip install matplotlib)", png, cmd);
}

void gb_converge_print_table(const bench_result *r, const uint32_t *budgets)
{
    printf("%s %dx%d (reference noise %.2e; kernel build cold %.2f s, warm %.2f s; scene setup %.2f s)\n", r->name,
           r->width, r->height, r->ref_noise, r->build_cold, r->build_warm, r->setup_seconds);
    printf("  %6s  %9s %9s %10s  %9s %9s %10s %10s\n", "spp", "pt s", "pt cpu s", "pt relMSE", "gbgi s", "gbgi cpu",
           "gbgi rel", "bias2/MSE");
    for (int i = 0; i < r->nb; i++) {
        if (!r->pt[i].done && !r->gb[i].done)
            continue;
        printf("  %6u  %9.3f %9.3f %10.3e  %9.3f %9.3f %10.3e %10.2f\n", budgets[i], r->pt[i].sec_mean,
               r->pt[i].cpu_mean, r->pt[i].rel_mean, r->gb[i].sec_mean, r->gb[i].cpu_mean, r->gb[i].rel_mean,
               r->gb[i].bias_share);
    }
    for (int k = 0; k < NUM_TARGETS; k++) {
        const target_result *T = &r->targets[k];
        printf("  target = pt @ %3u spp%s: relMSE %.3e, t_pt %.3f s, t_gbgi ", T->spp,
               T->pt_extrapolated ? " (extrapolated)" : "", T->err, T->t_pt);
        if (T->t_gbgi > 0)
            printf("%.3f s, ratio %.3f (%s; without kernel build %.3f; CPU time %.3f)\n", T->t_gbgi, T->ratio,
                   T->status, T->ratio_nobuild, T->ratio_cpu);
        else
            printf("never reached\n");
    }
}
