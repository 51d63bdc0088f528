/* SPDX-License-Identifier: MIT */
/* gbgi bench converge, the sweep over one scene: the renders (scene, tracer and render options
 * opened once, one timed render), one method's budgets × seeds, and the whole benchmark of a
 * scene against its reference (checks of the reference, warm-ups, pt then gbgi, statistics). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "bench/converge_internal.h"
#include "core/alloc.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/signal.h"
#include "image/exr.h"
#include "image/film.h"
#include "image/metrics.h"
#include "scene/environment.h"

#define NOISE_SHARE 0.2

/* ---------------------------------------------------------------------------- the renders */

/* CPU time of the whole process (all threads, PoCL's included): on a shared CPU it is far
 * steadier than wall time; both are reported. */
static double cpu_now(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0)
        return 0.0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void gb_converge_ctx_free(bench_ctx *c)
{
    gb_tracer_destroy(c->tracer);
    gb_scene_free(c->scene);
    memset(c, 0, sizeof *c);
}

gb_status gb_converge_ctx_open(bench_ctx *c, const bench_args *a, const char *path)
{
    memset(c, 0, sizeof *c);
    c->a = a;
    double t0 = gb_time_now(), c0 = cpu_now();
    gb_status st = gb_scene_load(path, NULL, &c->scene);
    if (st)
        return st;
    /* The environment its extras name, as gbgi render lights it without --env options. */
    gb_env_settings none, env;
    memset(&none, 0, sizeof none);
    if ((st = gb_env_settings_merge(&c->scene->env_extras, &none, &env)) ||
        ((env.set & (GB_ENV_SET_MAP | GB_ENV_SET_COLOR)) && (st = gb_environment_load(&env, &c->scene->env)))) {
        gb_converge_ctx_free(c);
        return st;
    }
    if ((st = gb_tracer_create(c->scene, &c->tracer))) {
        gb_converge_ctx_free(c);
        return st;
    }
    c->setup_seconds = gb_time_now() - t0;
    c->setup_cpu = cpu_now() - c0;
    gb_render_opts *o = &c->o;
    o->threads = a->threads > 0 ? (int)a->threads : omp_get_max_threads();
    o->quiet = 1;
    o->max_depth = a->max_depth > 0 ? (int)a->max_depth : (c->scene->max_depth > 0 ? c->scene->max_depth : 32);
    float aspect = c->scene->cameras[0].aspect;
    o->width = a->width > 0 ? (int)a->width : (c->scene->width > 0 ? c->scene->width : 256);
    if (a->height > 0)
        o->height = (int)a->height;
    else if (c->scene->height > 0 && a->width <= 0)
        o->height = c->scene->height;
    else if (aspect > 0.0f)
        o->height = (int)fmaxf(1.0f, roundf((float)o->width / aspect));
    else
        o->height = o->width;
    if (c->tracer->num_emitters == 0)
        gb_warnf("%s: the scene has no emitter: every image will be black", c->scene->path);
    return GB_OK;
}

/* One render into rgb (3 floats per pixel). seconds includes the scene setup. */
gb_status gb_converge_render_one(bench_ctx *c, int gbgi, uint32_t spp, uint64_t seed, float *rgb, double *seconds,
                                 double *render_seconds, double *build_seconds, double *cpu_seconds,
                                 gb_gbgi_stats *gs_out)
{
    gb_render_opts o = c->o;
    o.spp = spp;
    o.emit_rays = (uint32_t)(gbgi ? c->a->emit_rays : c->a->pt_emit_rays); /* 0: the integrator's default */
    o.seed = seed;
    gb_film film = {0};
    gb_render_stats rs = {0};
    gb_gbgi_stats gs = {0};
    double t0 = gb_time_now(), c0 = cpu_now();
    gb_status st = gb_film_init(&film, o.width, o.height);
    if (st)
        return st;
    if (gbgi) {
        gb_gbgi_opts g = c->a->g;
        g.checkpoint = NULL;
        g.resume = 0;
        st = gb_gbgi_render(c->tracer, &o, &g, &film, &rs, &gs);
    } else {
        st = gb_pt_render(c->tracer, &o, &film, &rs);
    }
    if (!st)
        gb_film_resolve(&film, rgb);
    gb_film_cleanup(&film);
    double t1 = gb_time_now();
    if (cpu_seconds)
        *cpu_seconds = c->setup_cpu + (cpu_now() - c0);
    *seconds = c->setup_seconds + (t1 - t0);
    *render_seconds = rs.seconds;
    *build_seconds = gbgi ? gs.build_seconds : 0.0;
    if (gs_out)
        *gs_out = gs;
    return st;
}

/* ----------------------------------------------------------------------------- one scene */

void gb_converge_result_free(bench_result *r)
{
    for (int i = 0; i < MAX_BUDGETS; i++) {
        gb_free(r->pt[i].img0);
        gb_free(r->pt[i].sum);
        gb_free(r->gb[i].img0);
        gb_free(r->gb[i].sum);
        r->pt[i].img0 = r->gb[i].img0 = NULL;
        r->pt[i].sum = r->gb[i].sum = NULL;
    }
}

const char *gb_converge_base_name(const char *path, char *out, size_t size)
{
    const char *s = strrchr(path, '/');
    s = s ? s + 1 : path;
    snprintf(out, size, "%s", s);
    char *dot = strrchr(out, '.');
    if (dot && dot != out)
        *dot = 0;
    return out;
}

/* Runs one method's budgets and seeds. */
static gb_status run_method(bench_ctx *c, bench_result *r, int gbgi, const float *ref, float *img, double *cold)
{
    const bench_args *a = c->a;
    size_t n = (size_t)r->width * r->height * 3;
    point *P = gbgi ? r->gb : r->pt;
    double t_start = gb_time_now();
    int total = r->nb * a->seeds, count = 0;
    for (int i = 0; i < r->nb; i++) {
        point *p = &P[i];
        p->sum = gb_calloc(n, sizeof(double));
        p->img0 = gb_malloc_array(n, sizeof(float));
        if (!p->sum || !p->img0)
            return gb_errorf(GB_NOMEM, "out of memory for the benchmark images");
        double worst = 0.0;
        for (int k = 0; k < a->seeds; k++) {
            gb_gbgi_stats gs;
            gb_status st = gb_converge_render_one(c, gbgi, a->budgets[i], 1 + (uint64_t)k, img, &p->sec[k],
                                                  &p->rsec[k], &p->build[k], &p->cpu[k], &gs);
            if (st)
                return st;
            if (gb_interrupted())
                return gb_errorf(GB_INTERRUPTED, "%s: interrupted", r->name);
            if (gbgi && !r->device[0])
                snprintf(r->device, sizeof r->device, "%s", gs.device);
            if (cold && *cold < 0)
                *cold = p->build[k];
            gb_metrics m;
            gb_metrics_compute(img, ref, r->width, r->height, &m);
            p->rel[k] = m.relmse;
            p->rmse[k] = m.rmse;
            if (m.nonfinite)
                gb_warnf("%s: %s %u spp seed %d: %ld non-finite pixels skipped by the metrics", r->name,
                         gbgi ? "gbgi" : "pt", a->budgets[i], k, m.nonfinite);
            for (size_t j = 0; j < n; j++)
                p->sum[j] += img[j];
            if (k == 0)
                memcpy(p->img0, img, n * sizeof(float));
            p->done = k + 1;
            if (p->sec[k] > worst)
                worst = p->sec[k];
            count++;
            if (!a->quiet)
                fprintf(stderr, "[converge] %s %-4s %5u spp seed %d: %7.3f s relMSE %.4e   (%d/%d, %.0f s)\n",
                        r->name, gbgi ? "gbgi" : "pt", a->budgets[i], k, p->sec[k], p->rel[k], count, total,
                        gb_time_now() - t_start);
        }
        if (a->time_cap > 0 && worst > a->time_cap && i + 1 < r->nb) {
            gb_warnf("%s: %s: a %u-spp render took %.1f s > --time-cap %.1f s: larger budgets skipped", r->name,
                     gbgi ? "gbgi" : "pt", a->budgets[i], worst, a->time_cap);
            break;
        }
    }
    return GB_OK;
}

/* Benchmarks one scene against ref_path. Fills r (caller frees with gb_converge_result_free). */
gb_status gb_converge_bench_scene(const bench_args *a, const char *scene_path, const char *ref_path,
                                  bench_result *r, float **ref_out)
{
    memset(r, 0, sizeof *r);
    r->eq_gb = r->eq_pt = -1;
    gb_converge_base_name(scene_path, r->name, sizeof r->name);
    r->nb = a->nbudgets;
    r->ref_noise = NAN;
    r->ref_spp = NAN;
    bench_ctx c;
    float *ref = NULL, *img = NULL;
    gb_status st = gb_converge_ctx_open(&c, a, scene_path);
    if (st) {
        r->error = "scene failed to load";
        return st;
    }
    r->width = c.o.width;
    r->height = c.o.height;
    r->setup_seconds = c.setup_seconds;
    r->setup_cpu = c.setup_cpu;
    int rw = 0, rh = 0;
    if ((st = gb_exr_read(ref_path, &rw, &rh, &ref))) {
        r->error = "no reference";
        goto done;
    }
    if (rw != r->width || rh != r->height) {
        st = gb_errorf(GB_USAGE, "%s: the reference is %dx%d but the benchmark renders %dx%d (use --width/--height)",
                       ref_path, rw, rh, r->width, r->height);
        r->error = "reference size differs";
        goto done;
    }
    long bad = 0;
    for (size_t i = 0; i < (size_t)rw * rh * 3; i++)
        bad += !isfinite(ref[i]) || fabsf(ref[i]) > 1e20f;
    if (bad) {
        st = gb_errorf(GB_RANGE, "%s: the reference has %ld non-finite or absurd (> 1e20) values; render it again",
                       ref_path, bad);
        r->error = "reference has non-finite values";
        goto done;
    }
    gb_exr_attr_value v;
    if (gb_exr_read_attr(ref_path, "gbgi:ref_noise_relmse", &v) == GB_OK && v.type == GB_ATTR_FLOAT)
        r->ref_noise = v.f;
    else
        gb_log_clear_last_error();
    if (gb_exr_read_attr(ref_path, "gbgi:spp", &v) == GB_OK && v.type == GB_ATTR_INT)
        r->ref_spp = v.i;
    else
        gb_log_clear_last_error();
    if (!isfinite(r->ref_noise)) {
        if (!a->force) {
            st = gb_errorf(GB_USAGE,
                           "%s: the reference carries no noise estimate (gbgi:ref_noise_relmse); make it with "
                           "'gbgi bench converge SCENE --make-reference OUT.exr' or pass --force",
                           ref_path);
            r->error = "reference noise unknown";
            goto done;
        }
        gb_warnf("%s: reference noise unknown (--force): errors below it are meaningless", ref_path);
        r->ref_noise = 0.0;
    }
    size_t n = (size_t)r->width * r->height * 3;
    img = gb_malloc_array(n, sizeof(float));
    if (!img) {
        st = gb_errorf(GB_NOMEM, "out of memory");
        goto done;
    }
    /* Warm-ups (discarded): first-touch costs for pt, the cold kernel build for gbgi. */
    double sec, rsec, bsec;
    if ((st = gb_converge_render_one(&c, 0, 1, 999, img, &sec, &rsec, &bsec, NULL, NULL)))
        goto done;
    if ((st = run_method(&c, r, 0, ref, img, NULL)))
        goto done;
    /* Refuse a reference whose own noise is not well below pt's smallest error. */
    double min_pt = INFINITY;
    for (int i = 0; i < r->nb; i++)
        if (r->pt[i].done) {
            gb_converge_finish_point(&r->pt[i], ref, n, r->ref_noise, img, r->width, r->height);
            if (r->pt[i].rel_mean < min_pt)
                min_pt = r->pt[i].rel_mean;
        }
    if (r->ref_noise > NOISE_SHARE * min_pt) {
        if (!a->force) {
            st = gb_errorf(GB_RANGE,
                           "%s: the reference is too noisy: its relMSE %.3e is above %.1f x the smallest pt error "
                           "measured (%.3e at %u spp); render a longer reference (--ref-spp) or use smaller --budgets",
                           ref_path, r->ref_noise, NOISE_SHARE, min_pt, a->budgets[r->nb - 1]);
            r->error = "reference too noisy";
            goto done;
        }
        gb_warnf("%s: reference noise %.3e above %.1f x pt's smallest error %.3e (--force)", ref_path, r->ref_noise,
                 NOISE_SHARE, min_pt);
    }
    r->build_cold = -1.0;
    gb_gbgi_stats gs;
    if ((st = gb_converge_render_one(&c, 1, 1, 999, img, &sec, &rsec, &r->build_cold, NULL, &gs)))
        goto done;
    snprintf(r->device, sizeof r->device, "%s", gs.device);
    if ((st = run_method(&c, r, 1, ref, img, NULL)))
        goto done;
    double bw = 0;
    int nbw = 0;
    for (int i = 0; i < r->nb; i++)
        if (r->gb[i].done) {
            gb_converge_finish_point(&r->gb[i], ref, n, r->ref_noise, img, r->width, r->height);
            for (int k = 0; k < r->gb[i].done; k++)
                bw += r->gb[i].build[k], nbw++;
        }
    r->build_warm = nbw ? bw / nbw : 0.0;
    gb_converge_compute_targets(r, a->budgets);
    r->ok = 1;
done:
    gb_free(img);
    gb_converge_ctx_free(&c);
    if (st == GB_OK && ref_out)
        *ref_out = ref;
    else
        gb_free(ref);
    return st;
}
