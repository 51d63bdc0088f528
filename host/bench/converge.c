/* SPDX-License-Identifier: MIT */
/* gbgi bench converge: error against wall time for pt and gbgi (issue 5).
 *
 * For one scene: renders pt and gbgi at doubling spp budgets with K seeds, measures each render's
 * wall time with everything a `gbgi render` pays (scene load and BVH once per scene, added to
 * every render; film, integrator, resolve; for gbgi the device setup and kernel build of every
 * call, whose cold and warm times are also reported apart), the relMSE and RMSE of each image
 * against a reference, bias² and variance from the mean image over seeds, and the equal-error
 * time ratio t_gbgi / t_pt at the errors pt reaches at 16, 64 and 256 spp (log–log
 * interpolation on the mean curves). A target that gbgi's error does not reach within its budgets
 * is "never" when its bias² alone is above the target or its curve has levelled off, and is
 * extrapolated (flagged) only while the curve still falls at least as fast as error ∝ t^-0.3.
 *
 * The reference: `--make-reference OUT.exr` renders it with pt as P independent parts (own
 * seeds, each kept as OUT.partI.exr so that a killed run resumes), averages them and stores the
 * reference's own noise, Σ(x_i − m)² / (P(P − 1)) per pixel in relMSE units, as the EXR attribute
 * gbgi:ref_noise_relmse. The benchmark refuses a reference whose noise is above 0.2 × the
 * smallest pt error it measures (--force overrides, with a warning).
 *
 * `--suite` runs every scene of a folder (default scenes/suite) against the references of a
 * cache folder (default ~/.cache/gbgi/refs, named <scene>_<W>x<H>.exr) and writes per-scene
 * JSON/CSV/plots, a Markdown table and a contact sheet PNG (per scene: reference, pt and gbgi at
 * about equal time, pt and gbgi error maps). */
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/signal.h"
#include "graph/gbgi.h"
#include "image/exr.h"
#include "image/film.h"
#include "image/metrics.h"
#include "image/png.h"
#include "scene/environment.h"
#include "scene/scene.h"
#include "trace/render.h"
#include "trace/tracer.h"

static const char usage_text[] =
    "usage: gbgi bench converge SCENE --reference REF.exr [options]\n"
    "       gbgi bench converge SCENE --make-reference OUT.exr [--ref-spp N] [--ref-parts P] [--width W --height H]\n"
    "       gbgi bench converge --suite [--scenes DIR] [--refs DIR] [--out DIR] [options]\n"
    "  --reference REF.exr   pt reference of the same size (made with --make-reference)\n"
    "  --seeds K             independent seeds per budget (default 4)\n"
    "  --budgets LIST        spp budgets, ascending, comma-separated (default 1,2,4,8,16,32,64,128,256)\n"
    "  --json OUT.json       results (per-budget means and spread, ratios, bias/variance)\n"
    "  --csv OUT.csv         one row per render: scene,method,spp,seed,seconds,render_seconds,build_seconds,relmse,rmse,cpu_seconds\n"
    "  --plot OUT.png        log-log error/time plot (runs tools/plot_converge.py on the CSV; needs matplotlib)\n"
    "  --sheet OUT.png       contact-sheet row: reference, pt and gbgi at about equal time, their error maps\n"
    "  --width W, --height H image size (default: scene extras, else 256)\n"
    "  --max-depth D         path segments (default: scene extras, else 32)\n"
    "  --threads N           host threads (default: all cores)\n"
    "  --time-cap S          stop raising a method's budget once one of its renders took more than S seconds\n"
    "  --force               use a reference even when its noise is too high (warns)\n"
    "  --quiet               no progress lines\n"
    "reference options:\n"
    "  --make-reference OUT  render a pt reference in parts and store its noise estimate\n"
    "  --ref-spp N           total spp of the reference (default 4096)\n"
    "  --ref-parts P         independent parts, P >= 2 (default 4)\n"
    "  --ref-seed S          seed of part 0; part i uses S + i (default 1000003; the benchmark uses 1..K)\n"
    "suite options:\n"
    "  --suite               run every .gltf/.glb scene of --scenes against --refs/<scene>_<W>x<H>.exr\n"
    "  --scenes DIR          (default " GB_SOURCE_DIR "/scenes/suite)\n"
    "  --refs DIR            (default ~/.cache/gbgi/refs)\n"
    "  --out DIR             outputs: <scene>.json/.csv/.png, table.md, contact.png (default bench-converge)\n"
    "  --only LIST           comma-separated scene names to run\n"
    "gbgi options: --voxel-px P, --gather M, --near-specular A, --rr-depth N, --aa K, --emit-rays K,\n"
    "              --voxel-filter F, --voxel-refine L, --sharp-indirect, --no-indirect-ring,\n"
    "              --glossy-voxels, --round-spp N, --mem-budget BYTES, --progressive, --device SPEC, --graph-host (as in gbgi render)\n"
    "pt option:    --pt-emit-rays K (the pt runs' --emit-rays; default 1)\n";

#define MAX_BUDGETS 24
#define MAX_SEEDS 64
#define REF_SEED_BASE 1000003u
#define NOISE_SHARE 0.2
#define NUM_TARGETS 3
static const uint32_t target_spp[NUM_TARGETS] = {16, 64, 256};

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

/* ---------------------------------------------------------------------------------- parsing */

/* A usage error: the message, then this command's usage (exit code 2). */
#define usage_error(fmt, arg) ((gb_status)gb_usage_error("gbgi bench converge", usage_text, (fmt), (arg)))

static int parse_budgets(const char *s, uint32_t *b, int *n)
{
    *n = 0;
    const char *p = s;
    while (*p) {
        char *end = NULL;
        errno = 0;
        long v = strtol(p, &end, 10);
        if (end == p || errno || v < 1 || v > (1L << 20) || *n >= MAX_BUDGETS)
            return 0;
        if (*n > 0 && (uint32_t)v <= b[*n - 1])
            return 0;
        b[(*n)++] = (uint32_t)v;
        if (*end == ',')
            end++;
        else if (*end)
            return 0;
        p = end;
    }
    return *n > 0;
}

static gb_status parse_args(int argc, char **argv, bench_args *a)
{
    enum { O_REF = 256, O_SEEDS, O_BUDGETS, O_JSON, O_CSV, O_PLOT, O_SHEET, O_WIDTH, O_HEIGHT, O_DEPTH, O_THREADS,
           O_TIMECAP, O_FORCE, O_QUIET, O_MAKEREF, O_REFSPP, O_REFPARTS, O_REFSEED, O_SUITE, O_SCENES, O_REFS, O_OUT, O_ONLY,
           O_VOXEL_PX, O_GATHER, O_NEAR, O_ROUND_SPP, O_MEM, O_PROGRESSIVE, O_DEVICE, O_GRAPH_HOST, O_RR_DEPTH, O_AA, O_EMIT, O_PT_EMIT, O_SHARP, O_NO_RING, O_GLOSSY, O_FILTER, O_REFINE };
    static const struct option opts[] = {
        {"reference", required_argument, 0, O_REF},   {"seeds", required_argument, 0, O_SEEDS},
        {"budgets", required_argument, 0, O_BUDGETS}, {"json", required_argument, 0, O_JSON},
        {"csv", required_argument, 0, O_CSV},         {"plot", required_argument, 0, O_PLOT},
        {"sheet", required_argument, 0, O_SHEET},     {"width", required_argument, 0, O_WIDTH},
        {"height", required_argument, 0, O_HEIGHT},   {"max-depth", required_argument, 0, O_DEPTH},
        {"threads", required_argument, 0, O_THREADS}, {"time-cap", required_argument, 0, O_TIMECAP},
        {"force", no_argument, 0, O_FORCE},           {"quiet", no_argument, 0, O_QUIET},
        {"make-reference", required_argument, 0, O_MAKEREF}, {"ref-spp", required_argument, 0, O_REFSPP},
        {"ref-parts", required_argument, 0, O_REFPARTS},
        {"ref-seed", required_argument, 0, O_REFSEED}, {"suite", no_argument, 0, O_SUITE},
        {"scenes", required_argument, 0, O_SCENES},   {"refs", required_argument, 0, O_REFS},
        {"out", required_argument, 0, O_OUT},         {"only", required_argument, 0, O_ONLY},
        {"voxel-px", required_argument, 0, O_VOXEL_PX}, {"gather", required_argument, 0, O_GATHER},
        {"near-specular", required_argument, 0, O_NEAR}, {"round-spp", required_argument, 0, O_ROUND_SPP},
        {"mem-budget", required_argument, 0, O_MEM},  {"progressive", no_argument, 0, O_PROGRESSIVE},
        {"device", required_argument, 0, O_DEVICE},   {"graph-host", no_argument, 0, O_GRAPH_HOST},
        {"rr-depth", required_argument, 0, O_RR_DEPTH}, {"aa", required_argument, 0, O_AA}, {"emit-rays", required_argument, 0, O_EMIT},
        {"pt-emit-rays", required_argument, 0, O_PT_EMIT}, {"sharp-indirect", no_argument, 0, O_SHARP},
        {"no-indirect-ring", no_argument, 0, O_NO_RING},
        {"glossy-voxels", no_argument, 0, O_GLOSSY},
        {"voxel-filter", required_argument, 0, O_FILTER}, {"voxel-refine", required_argument, 0, O_REFINE},
        {"help", no_argument, 0, 'h'},                {0, 0, 0, 0}};
    memset(a, 0, sizeof *a);
    gb_gbgi_opts_default(&a->g);
    a->seeds = 4;
    a->width = a->height = a->max_depth = -1;
    a->ref_spp = 4096;
    a->ref_parts = 4;
    a->ref_seed = REF_SEED_BASE;
    a->scenes_dir = GB_SOURCE_DIR "/scenes/suite";
    a->out_dir = "bench-converge";
    parse_budgets("1,2,4,8,16,32,64,128,256", a->budgets, &a->nbudgets);
    optind = 0;
    opterr = 0;
    int c, li = 0;
    while ((c = getopt_long(argc, argv, ":h", opts, &li)) != -1) {
        long v;
        char *end = NULL;
        switch (c) {
        case O_REF: a->reference = optarg; break;
        case O_SEEDS:
            if (!gb_parse_long(optarg, 1, MAX_SEEDS, &v))
                return usage_error("--seeds must be an integer in [1, 64], not '%s'", optarg);
            a->seeds = (int)v;
            break;
        case O_BUDGETS:
            if (!parse_budgets(optarg, a->budgets, &a->nbudgets))
                return usage_error("--budgets must be at most 24 ascending integers in [1, 1048576], not '%s'", optarg);
            break;
        case O_EMIT:
        case O_PT_EMIT:
            if (!gb_parse_long(optarg, 1, GB_EMIT_RAYS_MAX, &v))
                return usage_error("--emit-rays and --pt-emit-rays must be integers in [1, 256], not '%s'", optarg);
            *(c == O_EMIT ? &a->emit_rays : &a->pt_emit_rays) = v;
            break;
        case O_JSON: a->json = optarg; break;
        case O_CSV: a->csv = optarg; break;
        case O_PLOT: a->plot = optarg; break;
        case O_SHEET: a->sheet = optarg; break;
        case O_WIDTH:
            if (!gb_parse_long(optarg, 1, 16384, &a->width))
                return usage_error("--width must be an integer in [1, 16384], not '%s'", optarg);
            break;
        case O_HEIGHT:
            if (!gb_parse_long(optarg, 1, 16384, &a->height))
                return usage_error("--height must be an integer in [1, 16384], not '%s'", optarg);
            break;
        case O_DEPTH:
            if (!gb_parse_long(optarg, 1, 1024, &a->max_depth))
                return usage_error("--max-depth must be an integer in [1, 1024], not '%s'", optarg);
            break;
        case O_THREADS:
            if (!gb_parse_long(optarg, 1, 1024, &a->threads))
                return usage_error("--threads must be an integer in [1, 1024], not '%s'", optarg);
            break;
        case O_TIMECAP:
            a->time_cap = strtod(optarg, &end);
            if (!optarg[0] || *end || !(a->time_cap > 0.0) || !isfinite(a->time_cap))
                return usage_error("--time-cap must be a positive number of seconds, not '%s'", optarg);
            break;
        case O_FORCE: a->force = 1; break;
        case O_QUIET: a->quiet = 1; break;
        case O_MAKEREF: a->make_ref = optarg; break;
        case O_REFSPP:
            if (!gb_parse_long(optarg, 2, 1L << 24, &a->ref_spp))
                return usage_error("--ref-spp must be an integer in [2, 16777216], not '%s'", optarg);
            break;
        case O_REFPARTS:
            if (!gb_parse_long(optarg, 2, 256, &a->ref_parts))
                return usage_error("--ref-parts must be an integer in [2, 256], not '%s'", optarg);
            break;
        case O_REFSEED:
            a->ref_seed = strtoull(optarg, &end, 10);
            if (!optarg[0] || *end || optarg[0] == '-')
                return usage_error("--ref-seed must be a non-negative integer, not '%s'", optarg);
            break;
        case O_SUITE: a->suite = 1; break;
        case O_SCENES: a->scenes_dir = optarg; break;
        case O_REFS: a->refs_dir = optarg; break;
        case O_OUT: a->out_dir = optarg; break;
        case O_ONLY: a->only = optarg; break;
        case O_VOXEL_PX:
        case O_GATHER:
        case O_NEAR:
        case O_ROUND_SPP:
        case O_MEM:
        case O_PROGRESSIVE:
        case O_DEVICE:
        case O_RR_DEPTH:
        case O_AA:
        case O_SHARP:
        case O_NO_RING:
        case O_GLOSSY:
        case O_FILTER:
        case O_REFINE:
        case O_GRAPH_HOST: {
            char msg[192];
            if (gb_parse_gbgi_option(opts[li].name, optarg, &a->g, msg, sizeof msg) < 0)
                return usage_error("%s", msg);
            break;
        }
        case 'h': fputs(usage_text, stdout); return GB_INTERRUPTED;
        case ':': return usage_error("option '%s' needs a value", argv[optind - 1]);
        default: return usage_error("unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind < argc)
        a->scene = argv[optind++];
    if (optind < argc)
        return usage_error("unexpected argument '%s'", argv[optind]);
    if (a->suite) {
        if (a->scene || a->reference || a->make_ref)
            return usage_error("%s", "--suite takes no SCENE, --reference or --make-reference");
    } else {
        if (!a->scene)
            return usage_error("%s", "a SCENE is required (or --suite)");
        if (!a->make_ref && !a->reference)
            return usage_error("%s", "--reference REF.exr is required (make one with --make-reference OUT.exr)");
        if (a->make_ref && a->reference)
            return usage_error("%s", "--make-reference and --reference are exclusive");
    }
    if (a->ref_spp < a->ref_parts)
        return usage_error("%s", "--ref-spp must be at least --ref-parts");
    return GB_OK;
}

/* ---------------------------------------------------------------------------- the renders */

typedef struct bench_ctx {
    gb_scene *scene;
    gb_tracer *tracer;
    gb_render_opts o;
    double setup_seconds, setup_cpu;
    const bench_args *a;
} bench_ctx;

/* CPU time of the whole process (all threads, PoCL's included): on a shared CPU it is far
 * steadier than wall time; both are reported. */
static double cpu_now(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0)
        return 0.0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void ctx_free(bench_ctx *c)
{
    gb_tracer_destroy(c->tracer);
    gb_scene_free(c->scene);
    memset(c, 0, sizeof *c);
}

static gb_status ctx_open(bench_ctx *c, const bench_args *a, const char *path)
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
        ctx_free(c);
        return st;
    }
    if ((st = gb_tracer_create(c->scene, &c->tracer))) {
        ctx_free(c);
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
static gb_status render_one(bench_ctx *c, int gbgi, uint32_t spp, uint64_t seed, float *rgb, double *seconds,
                            double *render_seconds, double *build_seconds, double *cpu_seconds, gb_gbgi_stats *gs_out)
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

/* ------------------------------------------------------------------------------- reference */

static gb_status make_reference(const bench_args *a)
{
    bench_ctx c;
    gb_status st = ctx_open(&c, a, a->scene);
    if (st)
        return st;
    if ((st = gb_file_check_writable(a->make_ref))) {
        ctx_free(&c);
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
            if ((st = render_one(&c, 0, part_spp, a->ref_seed + (uint64_t)p, img, &sec, &rsec, &bsec, NULL, NULL)))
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
    ctx_free(&c);
    return st;
}

/* ------------------------------------------------------------------------------ statistics */

/* Per-pixel relMSE of the mean image, bias² and variance (relMSE units) over the seeds. */
static void finish_point(point *p, const float *ref, size_t n, double ref_noise, float *scratch, int w, int h)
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

static void compute_targets(bench_result *r, const uint32_t *budgets)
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

/* ---------------------------------------------------------------------------------- outputs */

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

static gb_status write_json(const char *path, const bench_result *r, const bench_args *a, const char *ref)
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

static gb_status write_csv(const char *path, const bench_result *r, const uint32_t *budgets)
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
static void run_plot(const char *csv, const char *png)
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

/* ---------------------------------------------------------------------------- contact sheet */

static void tonemap(const float *src, float *dst, size_t npx, double k)
{
    for (size_t i = 0; i < 3 * npx; i++) {
        double v = fmax(0.0, src[i] * k);
        dst[i] = (float)(v / (1.0 + v) * 1.6 > 1.0 ? 1.0 : v / (1.0 + v) * 1.6);
    }
}

static void errmap(const float *a, const float *ref, float *dst, size_t npx)
{
    for (size_t i = 0; i < npx; i++) {
        double e = 0;
        for (int c = 0; c < 3; c++) {
            double d = a[3 * i + c] - ref[3 * i + c];
            e += d * d / (ref[3 * i + c] * ref[3 * i + c] + 0.01);
        }
        /* sqrt(relSE) of 1 (100% error) is white, 0.33 red. */
        double v = sqrt(e / 3.0);
        v = v > 1.0 ? 1.0 : v;
        dst[3 * i + 0] = (float)fmin(1.0, 3.0 * v);
        dst[3 * i + 1] = (float)fmin(1.0, fmax(0.0, 3.0 * v - 1.0));
        dst[3 * i + 2] = (float)fmin(1.0, fmax(0.0, 3.0 * v - 2.0));
    }
}

#define SHEET_TILES 5
#define SHEET_GAP 2

/* One row of the contact sheet (reference, pt, gbgi, pt error, gbgi error) as a new float image
 * of (5 w + 4 gap) × h (times the zoom of small renders). NULL when the result lacks an equal-time pair or memory. */
static float *sheet_row(const bench_result *r, const float *ref, int *row_w, int *row_h)
{
    if (r->eq_gb < 0 || r->eq_pt < 0 || !r->gb[r->eq_gb].img0 || !r->pt[r->eq_pt].img0)
        return NULL;
    int w = r->width, h = r->height;
    size_t npx = (size_t)w * h;
    /* Small renders are magnified (nearest neighbour) to at least 128 pixels a side. */
    int zoom = w < 128 && h < 128 ? (128 + (w > h ? w : h) - 1) / (w > h ? w : h) : 1;
    int W = SHEET_TILES * w * zoom + (SHEET_TILES - 1) * SHEET_GAP, H = h * zoom;
    float *row = gb_calloc((size_t)W * H * 3, sizeof(float));
    float *tile = gb_malloc_array(npx * 3, sizeof(float));
    if (!row || !tile) {
        gb_free(row);
        gb_free(tile);
        return NULL;
    }
    for (size_t i = 0; i < (size_t)W * H * 3; i++)
        row[i] = 1.0f;
    double mean = 0;
    for (size_t i = 0; i < 3 * npx; i++)
        mean += isfinite(ref[i]) ? ref[i] : 0.0;
    mean /= 3.0 * (double)npx;
    double k = mean > 0 ? 0.5 / mean : 1.0;
    for (int t = 0; t < SHEET_TILES; t++) {
        const float *pt = r->pt[r->eq_pt].img0, *gb = r->gb[r->eq_gb].img0;
        switch (t) {
        case 0: tonemap(ref, tile, npx, k); break;
        case 1: tonemap(pt, tile, npx, k); break;
        case 2: tonemap(gb, tile, npx, k); break;
        case 3: errmap(pt, ref, tile, npx); break;
        default: errmap(gb, ref, tile, npx); break;
        }
        for (int y = 0; y < H; y++)
            for (int x = 0; x < w * zoom; x++)
                memcpy(row + 3 * ((size_t)y * W + (size_t)t * (w * zoom + SHEET_GAP) + (size_t)x),
                       tile + 3 * ((size_t)(y / zoom) * w + (size_t)(x / zoom)), 3 * sizeof(float));
    }
    gb_free(tile);
    *row_w = W;
    *row_h = H;
    return row;
}

/* ----------------------------------------------------------------------------- one scene */

static void result_free(bench_result *r)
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

static const char *base_name(const char *path, char *out, size_t size)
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
            gb_status st = render_one(c, gbgi, a->budgets[i], 1 + (uint64_t)k, img, &p->sec[k], &p->rsec[k],
                                      &p->build[k], &p->cpu[k], &gs);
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

/* Benchmarks one scene against ref_path. Fills r (caller frees with result_free). */
static gb_status bench_scene(const bench_args *a, const char *scene_path, const char *ref_path, bench_result *r,
                             float **ref_out)
{
    memset(r, 0, sizeof *r);
    r->eq_gb = r->eq_pt = -1;
    base_name(scene_path, r->name, sizeof r->name);
    r->nb = a->nbudgets;
    r->ref_noise = NAN;
    r->ref_spp = NAN;
    bench_ctx c;
    float *ref = NULL, *img = NULL;
    gb_status st = ctx_open(&c, a, scene_path);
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
    if ((st = render_one(&c, 0, 1, 999, img, &sec, &rsec, &bsec, NULL, NULL)))
        goto done;
    if ((st = run_method(&c, r, 0, ref, img, NULL)))
        goto done;
    /* Refuse a reference whose own noise is not well below pt's smallest error. */
    double min_pt = INFINITY;
    for (int i = 0; i < r->nb; i++)
        if (r->pt[i].done) {
            finish_point(&r->pt[i], ref, n, r->ref_noise, img, r->width, r->height);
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
    if ((st = render_one(&c, 1, 1, 999, img, &sec, &rsec, &r->build_cold, NULL, &gs)))
        goto done;
    snprintf(r->device, sizeof r->device, "%s", gs.device);
    if ((st = run_method(&c, r, 1, ref, img, NULL)))
        goto done;
    double bw = 0;
    int nbw = 0;
    for (int i = 0; i < r->nb; i++)
        if (r->gb[i].done) {
            finish_point(&r->gb[i], ref, n, r->ref_noise, img, r->width, r->height);
            for (int k = 0; k < r->gb[i].done; k++)
                bw += r->gb[i].build[k], nbw++;
        }
    r->build_warm = nbw ? bw / nbw : 0.0;
    compute_targets(r, a->budgets);
    r->ok = 1;
done:
    gb_free(img);
    ctx_free(&c);
    if (st == GB_OK && ref_out)
        *ref_out = ref;
    else
        gb_free(ref);
    return st;
}

static void print_table(const bench_result *r, const uint32_t *budgets)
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

static gb_status single(const bench_args *a)
{
    bench_result *r = gb_calloc(1, sizeof *r);
    if (!r)
        return gb_errorf(GB_NOMEM, "out of memory");
    float *ref = NULL;
    gb_status st;
    const char *outs[] = {a->json, a->csv, a->plot, a->sheet};
    for (int i = 0; i < 4; i++)
        if (outs[i] && (st = gb_file_check_writable(outs[i]))) {
            gb_free(r);
            return st;
        }
    if ((st = bench_scene(a, a->scene, a->reference, r, &ref)))
        goto done;
    print_table(r, a->budgets);
    if (a->json && (st = write_json(a->json, r, a, a->reference)))
        goto done;
    char csv_tmp[4096] = "";
    const char *csv = a->csv;
    if (!csv && a->plot) {
        snprintf(csv_tmp, sizeof csv_tmp, "%s.csv", a->plot);
        csv = csv_tmp;
    }
    if (csv && (st = write_csv(csv, r, a->budgets)))
        goto done;
    if (a->plot)
        run_plot(csv, a->plot);
    if (a->sheet) {
        int W = 0, H = 0;
        float *row = sheet_row(r, ref, &W, &H);
        if (row) {
            st = gb_png_write(a->sheet, W, H, row);
            gb_free(row);
        } else {
            gb_warnf("%s: no equal-time pair: contact sheet skipped", a->sheet);
        }
    }
done:
    gb_free(ref);
    result_free(r);
    gb_free(r);
    return st;
}

/* ---------------------------------------------------------------------------------- suite */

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

static gb_status suite(const bench_args *a)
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
            base_name(e->d_name, stem, sizeof stem);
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
        snprintf(table[s], 512, "| %s | (not run) | | | | |", base_name(names[s], stem, sizeof stem));
    }
    for (int s = 0; s < count && !gb_interrupted(); s++) {
        char scene_path[4096], ref_path[8192], stem[256], out[8192];
        snprintf(scene_path, sizeof scene_path, "%s/%s", a->scenes_dir, names[s]);
        base_name(names[s], stem, sizeof stem);
        /* The reference is named by the render size, which needs the scene's extras. */
        bench_ctx c;
        if ((st = ctx_open(&c, a, scene_path))) {
            snprintf(table[s], 512, "| %s | — | — | — | — | scene failed to load |", stem);
            if (!first_err)
                first_err = st;
            continue;
        }
        int w = c.o.width, h = c.o.height;
        ctx_free(&c);
        snprintf(ref_path, sizeof ref_path, "%s/%s_%dx%d.exr", refs, stem, w, h);
        fprintf(stderr, "[suite] %d/%d %s (%dx%d) against %s, %.0f s so far\n", s + 1, count, stem, w, h, ref_path,
                gb_time_now() - t0);
        float *ref = NULL;
        st = bench_scene(a, scene_path, ref_path, r, &ref);
        if (st) {
            snprintf(table[s], 512, "| %s | — | — | — | — | %s |", stem,
                     st == GB_INTERRUPTED ? "interrupted" : r->error ? r->error : "failed");
            if (!first_err)
                first_err = st;
            result_free(r);
            suite_write(a, S, 0);
            continue;
        }
        print_table(r, a->budgets);
        fflush(stdout);
        snprintf(out, sizeof out, "%s/%s.json", a->out_dir, stem);
        if ((st = write_json(out, r, a, ref_path)) && !first_err)
            first_err = st;
        char csv[8192];
        snprintf(csv, sizeof csv, "%s/%s.csv", a->out_dir, stem);
        if ((st = write_csv(csv, r, a->budgets)) && !first_err)
            first_err = st;
        snprintf(out, sizeof out, "%s/%s.png", a->out_dir, stem);
        if (!st)
            run_plot(csv, out);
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
        S->rows[s] = sheet_row(r, ref, &S->row_w[s], &S->row_h[s]);
        n_ok++;
        gb_free(ref);
        result_free(r);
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

gb_status gb_cmd_bench_converge(int argc, char **argv)
{
    bench_args a;
    gb_status st = parse_args(argc, argv, &a);
    if (st == GB_INTERRUPTED)
        return GB_OK;
    if (st)
        return st;
    if (a.make_ref)
        return make_reference(&a);
    if (a.suite)
        return suite(&a);
    return single(&a);
}
