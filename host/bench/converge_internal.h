/* SPDX-License-Identifier: MIT */
#ifndef GB_BENCH_CONVERGE_INTERNAL_H
#define GB_BENCH_CONVERGE_INTERNAL_H

/* Internal interface between the files of gbgi bench converge (converge.c says what each holds):
 * the options, one scene's results and the functions one file calls in another. Not for use
 * outside host/bench/converge*.c. */

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "core/status.h"
#include "graph/gbgi.h"
#include "scene/scene.h"
#include "trace/render.h"
#include "trace/tracer.h"

#define MAX_BUDGETS 24
#define MAX_SEEDS 64
#define NUM_TARGETS 3
#define SHEET_GAP 2

typedef struct bench_args {
    const char *scene, *reference, *json, *csv, *plot, *sheet;
    const char *make_ref, *scenes_dir, *refs_dir, *out_dir, *only;
    int suite, seeds, nbudgets, quiet, force;
    uint32_t budgets[MAX_BUDGETS];
    long width, height, max_depth, threads, ref_spp, ref_parts;
    unsigned long long ref_seed;
    double time_cap;
    long emit_rays, pt_emit_rays; /* 0: each integrator's default */
    gb_gbgi_opts g;
} bench_args;

/* One method's results at one budget. */
typedef struct point {
    int done;                       /* number of seeds rendered */
    double sec[MAX_SEEDS], rsec[MAX_SEEDS], build[MAX_SEEDS], cpu[MAX_SEEDS], rel[MAX_SEEDS], rmse[MAX_SEEDS];
    double sec_mean, build_mean, cpu_mean, rel_mean, rel_min, rel_max, rel_std, rmse_mean, rmse_std;
    double rel_of_mean, variance, bias2, bias_share;
    float *img0;                    /* seed 0's image */
    double *sum;                    /* Σ images over seeds (for the mean image) */
} point;

typedef struct target_result {
    uint32_t spp;
    int pt_extrapolated;
    double err, t_pt, t_pt_nobuild, t_pt_cpu;
    double t_gbgi, t_gbgi_nobuild, t_gbgi_cpu; /* < 0: not reached */
    const char *status;             /* "reached", "at_most", "extrapolated", "never" */
    double ratio, ratio_nobuild, ratio_cpu;
} target_result;

typedef struct bench_result {
    char name[256];
    int width, height, nb, ok;
    double ref_noise, ref_spp, setup_seconds, setup_cpu, build_cold, build_warm;
    char device[128];
    point pt[MAX_BUDGETS], gb[MAX_BUDGETS];
    target_result targets[NUM_TARGETS];
    int eq_gb, eq_pt;               /* budgets chosen as the equal-time pair (-1 if none) */
    const char *error;              /* why the scene failed (suite table), NULL if ok */
} bench_result;

typedef struct bench_ctx {
    gb_scene *scene;
    gb_tracer *tracer;
    gb_render_opts o;
    double setup_seconds, setup_cpu;
    const bench_args *a;
} bench_ctx;

/* converge_sweep.c */
gb_status gb_converge_ctx_open(bench_ctx *c, const bench_args *a, const char *path);
void gb_converge_ctx_free(bench_ctx *c);
gb_status gb_converge_render_one(bench_ctx *c, int gbgi, uint32_t spp, uint64_t seed, float *rgb, double *seconds,
                                 double *render_seconds, double *build_seconds, double *cpu_seconds,
                                 gb_gbgi_stats *gs_out);
gb_status gb_converge_bench_scene(const bench_args *a, const char *scene_path, const char *ref_path,
                                  bench_result *r, float **ref_out);
void gb_converge_result_free(bench_result *r);
const char *gb_converge_base_name(const char *path, char *out, size_t size);

/* converge_reference.c */
gb_status gb_converge_make_reference(const bench_args *a);

/* converge_stats.c */
void gb_converge_finish_point(point *p, const float *ref, size_t n, double ref_noise, float *scratch, int w, int h);
void gb_converge_compute_targets(bench_result *r, const uint32_t *budgets);

/* converge_report.c */
gb_status gb_converge_write_json(const char *path, const bench_result *r, const bench_args *a, const char *ref);
gb_status gb_converge_write_csv(const char *path, const bench_result *r, const uint32_t *budgets);
void gb_converge_run_plot(const char *csv, const char *png);
void gb_converge_print_table(const bench_result *r, const uint32_t *budgets);

/* converge_sheet.c */
float *gb_converge_sheet_row(const bench_result *r, const float *ref, int *row_w, int *row_h);

/* converge_suite.c */
gb_status gb_converge_suite(const bench_args *a);

#endif
