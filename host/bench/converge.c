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
 * about equal time, pt and gbgi error maps).
 *
 * This file is the command: its arguments, one scene's run and outputs, the entry point. The
 * parts it calls are named after what they are (converge_internal.h): the sweep over one scene
 * (converge_sweep.c), the reference (converge_reference.c), the statistics (converge_stats.c),
 * the report (converge_report.c), the contact sheet (converge_sheet.c) and the suite
 * (converge_suite.c). */
#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/converge_internal.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
#include "image/png.h"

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

#define REF_SEED_BASE 1000003u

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

/* ----------------------------------------------------------------------------- one scene */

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
    if ((st = gb_converge_bench_scene(a, a->scene, a->reference, r, &ref)))
        goto done;
    gb_converge_print_table(r, a->budgets);
    if (a->json && (st = gb_converge_write_json(a->json, r, a, a->reference)))
        goto done;
    char csv_tmp[4096] = "";
    const char *csv = a->csv;
    if (!csv && a->plot) {
        snprintf(csv_tmp, sizeof csv_tmp, "%s.csv", a->plot);
        csv = csv_tmp;
    }
    if (csv && (st = gb_converge_write_csv(csv, r, a->budgets)))
        goto done;
    if (a->plot)
        gb_converge_run_plot(csv, a->plot);
    if (a->sheet) {
        int W = 0, H = 0;
        float *row = gb_converge_sheet_row(r, ref, &W, &H);
        if (row) {
            st = gb_png_write(a->sheet, W, H, row);
            gb_free(row);
        } else {
            gb_warnf("%s: no equal-time pair: contact sheet skipped", a->sheet);
        }
    }
done:
    gb_free(ref);
    gb_converge_result_free(r);
    gb_free(r);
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
        return gb_converge_make_reference(&a);
    if (a.suite)
        return gb_converge_suite(&a);
    return single(&a);
}
