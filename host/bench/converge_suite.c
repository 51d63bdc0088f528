/* SPDX-License-Identifier: MIT */
/* gbgi bench converge --suite: every scene of a folder against its cached reference, each
 * scene's report, and the summary (table.md, contact.png) rewritten after every scene. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "bench/converge_internal.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/signal.h"
#include "image/png.h"

static void format_ratio(char *buf, size_t size, const target_result *T)
{
    if (T->ratio <= 0)
        snprintf(buf, size, "never");
    else if (!strcmp(T->status, "at_most"))
        snprintf(buf, size, "≤ %.2f", T->ratio);
    else if (!strcmp(T->status, "extrapolated"))
        snprintf(buf, size, "~%.2f (extrap.)", T->ratio);
    else
        snprintf(buf, size, "%.2f", T->ratio);
    if (T->pt_extrapolated && T->ratio > 0) {
        size_t l = strlen(buf);
        snprintf(buf + l, size - l, "*");
    }
    size_t l = strlen(buf);
    if (T->ratio_cpu > 0)
        snprintf(buf + l, size - l, " / %.2f", T->ratio_cpu);
    else
        snprintf(buf + l, size - l, " / never");
}

static int cmp_str(const void *x, const void *y)
{
    return strcmp(*(const char *const *)x, *(const char *const *)y);
}

static int name_listed(const char *list, const char *name)
{
    if (!list)
        return 1;
    size_t ln = strlen(name);
    for (const char *p = list; *p;) {
        const char *e = strchr(p, ',');
        size_t l = e ? (size_t)(e - p) : strlen(p);
        if (l == ln && !strncmp(p, name, l))
            return 1;
        if (!e)
            break;
        p = e + 1;
    }
    return 0;
}

static gb_status mkdir_p(const char *dir)
{
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            mkdir(buf, 0777);
            *p = '/';
        }
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return gb_errorf(GB_IO, "%s: cannot create folder", dir);
    return GB_OK;
}

/* Suite bookkeeping: the table rows and contact-sheet rows so far, and the sums of the means. */
typedef struct suite_acc {
    int count;
    char (*table)[512];
    float **rows;
    int *row_w, *row_h;
    double sum_ratio[NUM_TARGETS], sum_cpu[NUM_TARGETS], sum_share;
    int n_ratio[NUM_TARGETS], n_cpu[NUM_TARGETS], n_never[NUM_TARGETS], n_share;
    double t0;
} suite_acc;

/* Writes table.md and contact.png from what is done so far (after every scene, so that a run
 * cut short keeps its results). */
static gb_status suite_write(const bench_args *a, suite_acc *S, int final)
{
    gb_status st = GB_OK;
    /* Markdown S->table. */
    {
        char path[8192], tmp[8300];
        snprintf(path, sizeof path, "%s/table.md", a->out_dir);
        FILE *f = NULL;
        if ((st = gb_file_create_tmp(path, tmp, sizeof tmp, &f)))
            return st;
        fprintf(f, "Equal-error time ratio t_gbgi / t_pt (lower is better) at the relMSE pt reaches at 16, 64 and "
                   "256 spp, as wall time with everything included / process CPU time; %d seeds, budgets",
                a->seeds);
        for (int i = 0; i < a->nbudgets; i++)
            fprintf(f, "%s%u", i ? "," : " ", a->budgets[i]);
        char vpx[32] = "auto";
        if (a->g.voxel_px > 0.0f)
            snprintf(vpx, sizeof vpx, "%g", a->g.voxel_px);
        fprintf(f, " spp; gbgi --voxel-px %s --gather %u --emit-rays %u --voxel-filter %s --voxel-refine %u%s%s%s%s.\n\n",
                vpx, a->g.gather, a->emit_rays ? (unsigned)a->emit_rays : GB_GBGI_EMIT_RAYS, a->g.box_filter ? "box" : "tent", a->g.refine, a->g.sharp_indirect ? " --sharp-indirect" : "",
                a->g.no_ring ? " --no-indirect-ring" : "", a->g.glossy_voxels ? " --glossy-voxels" : "", a->g.progressive ? " --progressive" : "");
        fprintf(f, "| scene | ratio @16 | ratio @64 | ratio @256 | gbgi bias²/MSE at equal time | notes |\n");
        fprintf(f, "|---|---|---|---|---|---|\n");
        for (int s = 0; s < S->count; s++)
            fprintf(f, "%s\n", S->table[s]);
        fprintf(f, "| **mean (reached only)** |");
        for (int k = 0; k < NUM_TARGETS; k++) {
            if (S->n_ratio[k])
                fprintf(f, " %.2f / %.2f (%d never) |", S->sum_ratio[k] / S->n_ratio[k],
                        S->n_cpu[k] ? S->sum_cpu[k] / S->n_cpu[k] : NAN, S->n_never[k]);
            else
                fprintf(f, " — (%d never) |", S->n_never[k]);
        }
        if (S->n_share)
            fprintf(f, " %.2f (mean) | paper: 0.52 at its 64-spp-like target |\n", S->sum_share / S->n_share);
        else
            fprintf(f, " — | paper: 0.52 |\n");
        fprintf(f, "\n`≤`: gbgi already below the target at its smallest budget; `~ (extrap.)`: beyond the largest "
                   "budget, extrapolated along gbgi's last slope; `*`: pt's target extrapolated from its largest "
                   "budget (error ∝ 1/spp); never: gbgi's error levels off above the target (bias floor).\n");
        if (S->n_share)
            fprintf(f, "Mean gbgi bias share at equal time: %.2f over %d scenes.\n", S->sum_share / S->n_share, S->n_share);
        fprintf(f, "Total benchmark time: %.0f s.\n", gb_time_now() - S->t0);
        if ((st = gb_file_close_commit(f, tmp, path)))
            return st;
        if (final)
            printf("wrote %s\n", path);
    }
    /* Contact sheet: S->rows stacked, padded to the widest. */
    {
        int W = 0, H = 0;
        for (int s = 0; s < S->count; s++)
            if (S->rows[s]) {
                if (S->row_w[s] > W)
                    W = S->row_w[s];
                H += S->row_h[s] + SHEET_GAP;
            }
        if (W > 0) {
            float *sheet = gb_malloc_array((size_t)W * H * 3, sizeof(float));
            if (!sheet) {
                st = gb_errorf(GB_NOMEM, "out of memory for the contact sheet");
                return st;
            }
            for (size_t i = 0; i < (size_t)W * H * 3; i++)
                sheet[i] = 1.0f;
            int y0 = 0;
            for (int s = 0; s < S->count; s++) {
                if (!S->rows[s])
                    continue;
                for (int y = 0; y < S->row_h[s]; y++)
                    memcpy(sheet + 3 * ((size_t)(y0 + y) * W), S->rows[s] + 3 * (size_t)y * S->row_w[s],
                           3 * (size_t)S->row_w[s] * sizeof(float));
                y0 += S->row_h[s] + SHEET_GAP;
            }
            char path[8192];
            snprintf(path, sizeof path, "%s/contact.png", a->out_dir);
            st = gb_png_write(path, W, H, sheet);
            gb_free(sheet);
            if (st)
                return st;
            if (final)
                printf("wrote %s (columns: reference, pt, gbgi at about equal time, pt error, gbgi error)\n", path);
        }
    }
    return GB_OK;
}

gb_status gb_converge_suite(const bench_args *a)
{
    char refs[4096];
    if (a->refs_dir)
        snprintf(refs, sizeof refs, "%s", a->refs_dir);
    else {
        const char *home = getenv("HOME");
        snprintf(refs, sizeof refs, "%s/.cache/gbgi/refs", home && *home ? home : ".");
    }
    gb_status st = mkdir_p(a->out_dir);
    if (st)
        return st;
    DIR *d = opendir(a->scenes_dir);
    if (!d)
        return gb_errorf(GB_IO, "%s: cannot open the scene folder", a->scenes_dir);
    char *names[256];
    int count = 0;
    struct dirent *e;
    while ((e = readdir(d)) && count < 256) {
        size_t l = strlen(e->d_name);
        if ((l > 5 && !strcmp(e->d_name + l - 5, ".gltf")) || (l > 4 && !strcmp(e->d_name + l - 4, ".glb"))) {
            char stem[256];
            gb_converge_base_name(e->d_name, stem, sizeof stem);
            if (!name_listed(a->only, stem))
                continue;
            names[count] = gb_malloc(l + 1);
            if (!names[count])
                break;
            memcpy(names[count++], e->d_name, l + 1);
        }
    }
    closedir(d);
    qsort(names, (size_t)count, sizeof names[0], cmp_str);
    if (count == 0) {
        st = gb_errorf(GB_IO, "%s: no .gltf/.glb scene to run", a->scenes_dir);
        goto out;
    }
    bench_result *r = gb_calloc(1, sizeof *r);
    suite_acc acc, *S = &acc;
    memset(S, 0, sizeof *S);
    S->count = count;
    S->table = gb_calloc((size_t)count, 512);
    S->rows = gb_calloc((size_t)count, sizeof(float *));
    S->row_w = gb_calloc((size_t)count, sizeof(int));
    S->row_h = gb_calloc((size_t)count, sizeof(int));
    int n_ok = 0;
    gb_status first_err = GB_OK;
    double t0 = gb_time_now();
    S->t0 = t0;
    char (*table)[512] = S->table;
    if (!r || !S->table || !S->rows || !S->row_w || !S->row_h) {
        st = gb_errorf(GB_NOMEM, "out of memory");
        goto free_all;
    }
    for (int s = 0; s < count; s++) {
        char stem[256];
        snprintf(table[s], 512, "| %s | (not run) | | | | |", gb_converge_base_name(names[s], stem, sizeof stem));
    }
    for (int s = 0; s < count && !gb_interrupted(); s++) {
        char scene_path[4096], ref_path[8192], stem[256], out[8192];
        snprintf(scene_path, sizeof scene_path, "%s/%s", a->scenes_dir, names[s]);
        gb_converge_base_name(names[s], stem, sizeof stem);
        /* The reference is named by the render size, which needs the scene's extras. */
        bench_ctx c;
        if ((st = gb_converge_ctx_open(&c, a, scene_path))) {
            snprintf(table[s], 512, "| %s | — | — | — | — | scene failed to load |", stem);
            if (!first_err)
                first_err = st;
            continue;
        }
        int w = c.o.width, h = c.o.height;
        gb_converge_ctx_free(&c);
        snprintf(ref_path, sizeof ref_path, "%s/%s_%dx%d.exr", refs, stem, w, h);
        fprintf(stderr, "[suite] %d/%d %s (%dx%d) against %s, %.0f s so far\n", s + 1, count, stem, w, h, ref_path,
                gb_time_now() - t0);
        float *ref = NULL;
        st = gb_converge_bench_scene(a, scene_path, ref_path, r, &ref);
        if (st) {
            snprintf(table[s], 512, "| %s | — | — | — | — | %s |", stem,
                     st == GB_INTERRUPTED ? "interrupted" : r->error ? r->error : "failed");
            if (!first_err)
                first_err = st;
            gb_converge_result_free(r);
            suite_write(a, S, 0);
            continue;
        }
        gb_converge_print_table(r, a->budgets);
        fflush(stdout);
        snprintf(out, sizeof out, "%s/%s.json", a->out_dir, stem);
        if ((st = gb_converge_write_json(out, r, a, ref_path)) && !first_err)
            first_err = st;
        char csv[8192];
        snprintf(csv, sizeof csv, "%s/%s.csv", a->out_dir, stem);
        if ((st = gb_converge_write_csv(csv, r, a->budgets)) && !first_err)
            first_err = st;
        snprintf(out, sizeof out, "%s/%s.png", a->out_dir, stem);
        if (!st)
            gb_converge_run_plot(csv, out);
        char cells[NUM_TARGETS][64];
        for (int k = 0; k < NUM_TARGETS; k++) {
            format_ratio(cells[k], sizeof cells[k], &r->targets[k]);
            if (r->targets[k].ratio > 0) {
                S->sum_ratio[k] += r->targets[k].ratio;
                S->n_ratio[k]++;
            } else {
                S->n_never[k]++;
            }
            if (r->targets[k].ratio_cpu > 0) {
                S->sum_cpu[k] += r->targets[k].ratio_cpu;
                S->n_cpu[k]++;
            }
        }
        char share[64] = "—";
        if (r->eq_gb >= 0) {
            snprintf(share, sizeof share, "%.2f (gbgi %u spp)", r->gb[r->eq_gb].bias_share, a->budgets[r->eq_gb]);
            S->sum_share += r->gb[r->eq_gb].bias_share;
            S->n_share++;
        }
        snprintf(table[s], 512, "| %s | %s | %s | %s | %s | ref noise %.1e |", stem, cells[0], cells[1], cells[2], share,
                 r->ref_noise);
        S->rows[s] = gb_converge_sheet_row(r, ref, &S->row_w[s], &S->row_h[s]);
        n_ok++;
        gb_free(ref);
        gb_converge_result_free(r);
        if ((st = suite_write(a, S, 0)) && !first_err)
            first_err = st;
    }
    if ((st = suite_write(a, S, 1)) && !first_err)
        first_err = st;
    printf("suite: %d of %d scenes benchmarked in %.0f s\n", n_ok, count, gb_time_now() - t0);
    st = first_err;
free_all:
    if (S->rows)
        for (int s = 0; s < count; s++)
            gb_free(S->rows[s]);
    gb_free(S->rows);
    gb_free(S->row_w);
    gb_free(S->row_h);
    gb_free(S->table);
    gb_free(r);
out:
    for (int s = 0; s < count; s++)
        gb_free(names[s]);
    return st;
}
