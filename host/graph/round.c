/* SPDX-License-Identifier: MIT */
/* gbgi rounds (DESIGN §1, §7): pass 1, graph, transfer, gather, film — repeated within a memory
 * budget, each round with its own seed, grid jitter and graph; the film is their spp-weighted
 * sum. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "common/pack.h"
#include "common/rng.h"
#include "core/alloc.h"
#include "core/log.h"
#include "core/progress.h"
#include "core/signal.h"
#include "dist/dist.h"
#include "gbgi/neighbours.h"
#include "graph/gbgi.h"
#include "graph/gbgi_cl.h"

/* Host bytes one hit record costs through a round: the record (76: see gb_records), graph
 * per-record arrays (voxel id, node, CSR slot, key: 20) and a share of voxels, edges and
 * weights (~48 measured on the Cornell box at 8 px voxels). */
#define GB_BYTES_PER_RECORD_ROUND 144u
/* Per pixel sample: first record, chain throughput, exact BSDF of the first vertex. */
#define GB_BYTES_PER_SAMPLE (4u + 12u + (uint32_t)sizeof(gb_bsdf))
/* Device bytes per record through a round: the 64-byte record, 48 bytes of keys and ids, the
 * voxel and edge hash tables (capacity up to 4× the records at load ≤ 0.5, 16 bytes a slot,
 * twice) and their scan temporaries; 320 covers the 297 measured on the Cornell box. Per
 * sample: first, chain, BSDF and the gathered colour (80). */
#define GB_DEVICE_BYTES_PER_RECORD 320u
#define GB_DEVICE_BYTES_PER_SAMPLE 80u
/* A camera-only sample's record (--aa): 76 bytes on the host; on the device its position,
 * normal, ω_o, material, key and voxel id (36; 48 with the lookup's temporaries). */
#define GB_BYTES_PER_QUERY 76u
#define GB_DEVICE_BYTES_PER_QUERY 48u
/* A round's working set, unless the budget is smaller: the memory a round takes is touched
 * fresh once (the pool keeps it for the rounds after), and fresh memory is dear: this 2-core
 * VM faults it in at 0.6-1.4 GB/s against 9 GB/s for a second pass, so that at 256² and 64 spp
 * bleeding's one 63-spp round of 3.8 GB (device and host) took 9.5-10.2 s, four of 16 spp
 * 6.0-6.9 s at the same relMSE. Rounds
 * stay at least GB_ROUND_MIN_SPP samples per pixel, since each round's graph shares only its
 * own records: at 96² and 64 spp, 8-spp rounds raised relMSE by 9-28% on bleeding,
 * large_dim_light and indirect_room, 16-spp rounds by 4-11%. */
#define GB_ROUND_TARGET_BYTES (1ull << 30)
#define GB_ROUND_MIN_SPP 16u
/* The largest render the defaults (voxel scale, ring threshold) were tuned on: past it the
 * voxel scale stops shrinking and the ring's threshold starts to (below). */
#define GB_TUNED_SPP 64u
#define GB_TUNED_VOXEL_PX 2.0f

/* The default voxel scale shrinks with the samples a render shares, as a kernel estimate's
 * bandwidth does (h ∝ N^(-1/6), progressive photon mapping's rate), from 4 px at 1 spp to
 * the tuned 2 px at 64 spp, and stays at 2 px beyond (1024 spp at 128², one seed against
 * 8192-spp references: 1.4 px was +30% relMSE on outdoor_sky, −18% on two_rooms, +2% on
 * stairs). A voxel's variance falls with its records, about px² × spp, and its bias grows
 * with its size, so small renders are better served by larger voxels: the fixed
 * `--voxel-px 2` against this rule, `bench converge` at 1-64 spp, two seeds, equal-error time
 * ratios at pt's 16-/64-/256-spp error: held-out sixteen at 128² 0.42/0.25/0.28 → 0.36/0.23/
 * 0.28, the suite at 96² 0.55/0.25/0.19 → 0.46/0.21/0.18, bias shares 0.07 → 0.07 and 0.13
 * → 0.15 (a fixed 3 px: 0.40/0.23/0.24 and 0.47/0.22/0.19 at bias shares 0.11 and 0.23). */
float gb_gbgi_auto_voxel_px(uint64_t spp)
{
    if (spp >= GB_TUNED_SPP)
        return GB_TUNED_VOXEL_PX;
    return GB_TUNED_VOXEL_PX * powf((float)GB_TUNED_SPP / (float)(spp ? spp : 1u), 1.0f / 6.0f);
}

/* The ring's test (gb_gbgi_ring_weight) has only its own round's records: a render of many
 * rounds at a fixed threshold lets each round through the same bias, about z·σ of one round,
 * and the average of the rounds keeps it while its noise falls. So once a render goes past
 * GB_TUNED_SPP the threshold falls with
 * the round's share of the samples so far, z² ∝ round_spp / total_spp, and the bias it lets
 * through falls as the average's noise does (σ/√k after k alike rounds, as --progressive's
 * z²/k). A render in one round, or within its first 64 spp, is as before. Held-out 128², 1024
 * spp against 8192-spp references (one seed): stairs 5.91e-4 → 5.27e-4, two_rooms 4.26e-5 →
 * 3.84e-5, outdoor_sky 3.91e-5 → 3.99e-5; 256 spp (three seeds): −5%, −3%, +5%. */
float gb_gbgi_ring_z2(uint32_t round_spp, uint64_t total_spp)
{
    uint64_t r = round_spp > GB_TUNED_SPP ? round_spp : GB_TUNED_SPP;
    return r >= total_spp ? GB_GBGI_RING_Z2 : GB_GBGI_RING_Z2 * (float)((double)r / (double)total_spp);
}

void gb_gbgi_opts_default(gb_gbgi_opts *g)
{
    memset(g, 0, sizeof *g);
    g->voxel_px = 0.0f; /* gb_gbgi_auto_voxel_px */
    g->gather = 8;
    g->near_specular = 0.15f;
    g->rr_depth = 2;
    g->aa = 1;
    g->refine = 2;
}

/* What a checkpoint must carry besides the film so that a resumed render continues with the
 * very rounds the uninterrupted one would have run, whatever the rank count: the film holds
 * rounds 0 .. round−1, added in round order; the later rounds' sizes follow from the records
 * per sample that the pilot measured and from any device-memory shrink. */
typedef struct checkpoint_blob {
    uint32_t magic, round, width, height;
    uint64_t seed, spp;
    float voxel_px;
    uint32_t budget_shrink;
    double recs_per_sample;
} checkpoint_blob;

/* "gbg3": recs_per_sample is the pilot's measurement, which sizes every later round; "gbg2"
 * checkpoints held the last round's, by which each next round was sized. */
#define CHECKPOINT_MAGIC 0x67626733u
#define CHECKPOINT_MAGIC_V2 0x67626732u

uint32_t gb_gbgi_round_spp(uint32_t left, double bytes_per_spp, uint64_t budget, uint32_t shrink, int even)
{
    if (left == 0u)
        return 0u;
    double fit = bytes_per_spp > 0.0 ? (double)budget / bytes_per_spp : (double)left;
    double want = bytes_per_spp > 0.0 ? (double)GB_ROUND_TARGET_BYTES / bytes_per_spp : (double)left;
    if (want < (double)GB_ROUND_MIN_SPP)
        want = (double)GB_ROUND_MIN_SPP;
    if (want < fit)
        fit = want;
    uint32_t spp = fit < 1.0 ? 1u : (fit > 65536.0 ? 65536u : (uint32_t)fit);
    if (shrink && spp > shrink)
        spp = shrink;
    if (spp > left)
        spp = left;
    if (even) {
        /* The rounds left as alike as they can be, so that the pool's buffers fit them all. */
        uint32_t k = (left + spp - 1u) / spp;
        spp = (left + k - 1u) / k;
    }
    return spp;
}

static uint64_t host_memory_bytes(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
    return (pages > 0 && size > 0) ? (uint64_t)pages * (uint64_t)size : (4ull << 30);
}

static void grid_init(gb_gbgi_params *grid, const gb_tracer *tr, const gb_render_opts *o, float voxel_px, uint64_t seed)
{
    const gb_scene *sc = tr->scene;
    const gb_camera *cam = &sc->cameras[o->camera];
    float pix = 2.0f * tanf(0.5f * cam->yfov) / (float)o->height;
    float dx = tr->scene_center[0] - cam->origin[0], dy = tr->scene_center[1] - cam->origin[1],
          dz = tr->scene_center[2] - cam->origin[2];
    float extent = fmaxf(2.0f * tr->scene_radius, sqrtf(dx * dx + dy * dy + dz * dz) + tr->scene_radius);
    /* 2^20 level-0 cells across the scene: levels 0..15 then cover cells from extent/2^20 to
     * extent/32, and camera-relative indices stay far inside the 2^14 of the key. */
    grid->h0 = fmaxf(extent, 1e-6f) / 1048576.0f;
    grid->level_scale = voxel_px * pix;
    /* Jitter (Binder et al.): a random grid offset per round turns voxel tiling into noise
     * that averages out over rounds (uniform over the largest cell, hence over every cell). */
    gb_rng rng = gb_rng_init(seed, 0x6a177e5u, 0);
    for (int k = 0; k < 3; k++) {
        grid->cam[k] = cam->origin[k];
        grid->jitter[k] = gb_rng_float(&rng);
    }
}

/* One round of the plan: everything a rank needs to render it. Rank 0 plans, the others
 * follow (gb_dist_bcast copies it as bytes: the ranks run the same build). */
typedef struct round_plan {
    uint32_t round;      /* its index; its seed is gb_mix64(seed·2^64/φ + round + 1) */
    uint32_t s_base;     /* samples per pixel of the rounds before it (the jitter sequence runs on) */
    uint32_t spp;
    uint32_t pilot;      /* 1: the 1-spp pilot that measures the records per sample */
    float voxel_px;      /* the voxel scale it uses */
    float voxel_px_next; /* the scale after it (--progressive shrinks it round by round) */
    float ring_z2;
    uint32_t pad;
} round_plan;

/* A step: rounds r[0 .. count) run at once, r[j] on rank j, and go into the film in that order
 * (their round order). count 0 ends the render with status stop. */
typedef struct step_header {
    uint32_t count;
    uint32_t stop; /* gb_status: GB_OK (all samples, or the time is up) or GB_INTERRUPTED */
} step_header;

/* What rank 0 keeps between steps: the state after the last round in the film. */
typedef struct plan_state {
    uint32_t round, done, total, budget_shrink;
    float voxel_px;
    double recs_per_sample; /* the pilot's measurement, or 4 when there was none */
    uint64_t budget;
    int any_device;         /* some rank renders on a device: size rounds for its bytes too */
    double t0, crit_spp;    /* --time: the clock's start, and the spp of the steps' largest rounds */
    double per_spp;         /* --time: seconds per spp of one rank (elapsed / crit_spp), 0 until measured */
} plan_state;

/* Bytes a path sample (with its aa − 1 camera-only samples) costs through a round at r records
 * per path, host or device (whichever is larger). */
static double bytes_per_sample(uint32_t aa, double r, int device)
{
    double host = (double)aa * GB_BYTES_PER_SAMPLE + (double)(aa - 1u) * GB_BYTES_PER_QUERY + r * GB_BYTES_PER_RECORD_ROUND;
    double dev = (double)aa * GB_DEVICE_BYTES_PER_SAMPLE + (double)(aa - 1u) * GB_DEVICE_BYTES_PER_QUERY +
                 r * GB_DEVICE_BYTES_PER_RECORD;
    return device ? fmax(host, dev) : host;
}

/* Rank 0: the next step's rounds, up to ranks of them, from the state after the last round
 * in the film. The plan depends on the options, the budget (the smallest of the ranks'), the
 * pilot's measurement and any shrink after a device OOM, never on the rank count, so that N
 * ranks run the rounds one process runs; only --time also follows rank 0's clock. */
static uint32_t plan_step(const gb_render_opts *o, const gb_gbgi_opts *g, const plan_state *ps, size_t npx,
                          uint32_t aa, uint32_t ranks, round_plan *r)
{
    uint32_t done = ps->done, round = ps->round, m = 0;
    float voxel_px = ps->voxel_px;
    double el = gb_time_now() - ps->t0, per_spp = ps->per_spp;
    while (m < ranks && done < ps->total) {
        /* Round size: gb_gbgi_round_spp (what the budget holds, at most a working set of
         * GB_ROUND_TARGET_BYTES; budget_shrink after a device OOM, which only default-sized
         * rounds retry), or --round-spp. The first round is a 1-spp pilot that measures
         * the records per sample (DESIGN §7), unless the whole render fits in half the budget
         * even at 16 records per sample (4× the usual): then the pilot's fixed cost (a round's
         * launches and transfers) buys nothing. With --time the pilot also measures speed. */
        /* Records per sample vary from round to round (Russian roulette from --rr-depth makes
         * path lengths geometric; a 1-spp pilot of a small image measures them to a few per
         * cent): rounds are sized for 15% more than measured so that they stay in the budget.
         * Every round after the pilot is sized by the pilot's measurement, so that the plan
         * is known before the rounds run (ranks run them at once). */
        int pilot = round == 0 && !g->round_spp;
        if (pilot && o->time_limit <= 0.0 &&
            bytes_per_sample(aa, 16.0, ps->any_device) * (double)npx * (double)(ps->total - done) <=
                0.5 * (double)ps->budget)
            pilot = 0;
        uint32_t spp = pilot ? 1u
                             : (g->round_spp ? g->round_spp
                                             : gb_gbgi_round_spp(ps->total - done,
                                                                 bytes_per_sample(aa, 1.15 * ps->recs_per_sample,
                                                                                  ps->any_device) *
                                                                     (double)npx,
                                                                 ps->budget, ps->budget_shrink, o->time_limit <= 0.0));
        if (spp > ps->total - done) /* an explicit --round-spp larger than what is left */
            spp = ps->total - done;
        if (o->time_limit > 0.0 && per_spp > 0.0) {
            double left = o->time_limit - el;
            uint32_t t_fit = (uint32_t)fmax(1.0, left / per_spp);
            if (spp > t_fit)
                spp = t_fit;
        }
        if (!(g->voxel_px > 0.0f) && !g->progressive && ps->total == UINT32_MAX)
            voxel_px = gb_gbgi_auto_voxel_px(done + spp); /* --time: by the samples so far */
        round_plan *p = &r[m++];
        memset(p, 0, sizeof *p);
        p->round = round;
        p->s_base = done;
        p->spp = spp;
        p->pilot = (uint32_t)pilot;
        p->voxel_px = voxel_px;
        p->ring_z2 = g->progressive ? GB_GBGI_RING_Z2 / (float)(round + 1) : gb_gbgi_ring_z2(spp, done + spp);
        done += spp;
        round++;
        if (g->progressive) {
            /* Progressive photon mapping's radius rule (Hachisuka et al. 2008) with α = 2/3:
             * h²_{i+1} = h²_i (i + α)/(i + 1). The voxel scale shrinks like i^(-1/6), slowly
             * enough that samples per voxel still grow and bias falls to zero. */
            voxel_px *= sqrtf(((float)round - 1.0f + 2.0f / 3.0f) / (float)round);
        }
        p->voxel_px_next = voxel_px;
        if (pilot)
            break; /* the rounds after it wait for its measurement */
    }
    return m;
}

/* What one round measured, for the stats and the pilot. */
typedef struct round_result {
    uint64_t records, queries, samples;
    uint32_t voxels, edges, nodes, slices;
} round_result;

/* Renders round p into sums (3 doubles per pixel, the sum over its spp samples, each the mean
 * of its aa camera samples): pass 1, then the graph stages on the device or the host. */
static gb_status render_round(const gb_tracer *tr, const gb_render_opts *o, const gb_gbgi_opts *g, gb_gbgi_device *dev,
                              const round_plan *p, gb_records *rows, gb_records *rec, gb_records *qrec,
                              gb_samples *smp, double *sums, gb_progress *prog, int first, gb_render_stats *rs,
                              gb_gbgi_stats *gs, round_result *res)
{
    const gb_scene *sc = tr->scene;
    const size_t npx = (size_t)o->width * o->height;
    const uint32_t aa = g->aa ? g->aa : 1u;
    uint64_t seed_r = gb_mix64(o->seed * 0x9e3779b97f4a7c15ull + p->round + 1);
    gb_graph gr = {0};
    gb_gbgi_params grid;
    memset(&grid, 0, sizeof grid);
    memset(res, 0, sizeof *res);
    double tr0 = gb_time_now(), ta;
    for (size_t i = 0; i < npx * 3; i++)
        sums[i] = 0.0;
    grid_init(&grid, tr, o, p->voxel_px, seed_r);
    grid.flags = (g->exact_gather ? GB_GBGI_EXACT_GATHER : 0u) | (g->box_filter ? GB_GBGI_BOX_FILTER : 0u) |
                 (g->sharp_indirect ? GB_GBGI_SHARP_INDIRECT : 0u) | (g->no_ring ? GB_GBGI_NO_RING : 0u);
    grid.refine = g->refine;
    grid.ring_z2 = p->ring_z2;
    gb_status st = gb_gbgi_pass1(tr, o, g, seed_r, p->s_base, p->spp, rows, dev ? NULL : rec, dev ? NULL : qrec, smp,
                                 sums, &rs->rays, &rs->nonfinite);
    ta = gb_time_now();
    gs->stage[GB_STAGE_PASS1] += ta - tr0;
    for (int y = 0; y < o->height; y++) {
        res->records += rows[y].count; /* rec holds them only for the host reference */
        res->queries += rows[o->height + y].count;
    }
    res->samples = smp->count;
    uint32_t max_slices = o->max_depth > 2 ? (uint32_t)(o->max_depth - 2) : 0u;
    if (!st && dev) {
        grid.spp = p->spp * aa; /* samples per pixel: sample j is pixel j / spp */
        grid.aa = aa;
        grid.gather_m = g->gather;
        grid.seed_lo = (uint32_t)seed_r;
        grid.seed_hi = (uint32_t)(seed_r >> 32);
        gb_gbgi_round_stats drs;
        /* A process's first round launches every kernel for the first time: PoCL compiles
         * each one then (seconds, cold), a GPU driver may too. */
        if (first)
            gb_progress_phase(prog, "first round: the kernels compile on first use (cached for later runs)");
        st = gb_gbgi_device_round(dev, rows, rows + o->height, (uint32_t)o->height, smp, grid, max_slices, sums, &drs);
        gb_progress_phase(prog, NULL);
        for (int k = 0; k < GB_STAGE_COUNT; k++)
            gs->stage[k] += drs.stage[k];
        rs->nonfinite += drs.nonfinite;
        res->slices = drs.slices;
        res->voxels = drs.voxels;
        res->edges = drs.edges;
        res->nodes = drs.nodes;
    } else if (!st) {
        st = gb_graph_build_host(sc, rec, grid, &gr);
        double tb = gb_time_now();
        gs->stage[GB_STAGE_VOXELS] += tb - ta;
        if (!st)
            res->slices = gb_graph_transfer_host(&gr, max_slices);
        double tc = gb_time_now();
        gs->stage[GB_STAGE_TRANSFER] += tc - tb;
        if (!st)
            rs->nonfinite += gb_graph_gather_host(sc, rec, qrec, smp, &gr, grid, g->gather, seed_r, p->spp * aa, aa,
                                                  g->exact_gather, sums);
        gs->stage[GB_STAGE_GATHER] += gb_time_now() - tc;
        res->voxels = gr.num_voxels;
        res->edges = gr.num_edges;
        res->nodes = gr.num_nodes;
    }
    gb_graph_free(&gr);
    if (!st && aa > 1u) /* sums hold spp·aa camera samples per pixel: their mean, spp-weighted */
        for (size_t i = 0; i < npx * 3; i++)
            sums[i] /= (double)aa;
    return st;
}

static gb_status save_checkpoint(const gb_render_opts *o, const gb_gbgi_opts *g, const plan_state *ps,
                                 const gb_film *film)
{
    checkpoint_blob cb;
    memset(&cb, 0, sizeof cb);
    cb.magic = CHECKPOINT_MAGIC;
    cb.round = ps->round;
    cb.width = (uint32_t)o->width;
    cb.height = (uint32_t)o->height;
    cb.seed = o->seed;
    cb.spp = ps->done;
    cb.voxel_px = ps->voxel_px;
    cb.budget_shrink = ps->budget_shrink;
    cb.recs_per_sample = ps->recs_per_sample;
    return gb_film_save(film, g->checkpoint, &cb, sizeof cb);
}

static gb_status load_checkpoint(const gb_render_opts *o, const gb_gbgi_opts *g, plan_state *ps, gb_film *film)
{
    checkpoint_blob cb;
    gb_status st = gb_film_load(film, g->checkpoint, &cb, sizeof cb);
    if (st)
        return st;
    if (cb.magic == CHECKPOINT_MAGIC_V2)
        return gb_errorf(GB_USAGE,
                         "%s: checkpoint of an older gbgi, whose rounds after the pilot were sized otherwise: "
                         "render again without --resume",
                         g->checkpoint);
    if (cb.magic != CHECKPOINT_MAGIC || cb.width != (uint32_t)o->width || cb.height != (uint32_t)o->height ||
        cb.seed != o->seed)
        return gb_errorf(GB_USAGE, "%s: checkpoint does not belong to this render (size or seed differ)",
                         g->checkpoint);
    ps->round = cb.round;
    ps->done = (uint32_t)cb.spp;
    ps->voxel_px = cb.voxel_px;
    ps->budget_shrink = cb.budget_shrink;
    ps->recs_per_sample = cb.recs_per_sample;
    gb_infof("gbgi: resuming from %s after round %u (%u spp)", g->checkpoint, ps->round, ps->done);
    return GB_OK;
}

/* The round (or size) that the test hook in the variable name gives (UINT32_MAX: not set). */
static uint32_t hook_round(const char *name)
{
    const char *v = getenv(name);
    return v && *v ? (uint32_t)strtoul(v, NULL, 10) : UINT32_MAX;
}

/* Rounds across ranks (issue 24). Each step, rank 0 plans up to one round per rank and
 * broadcasts the plan; rank j renders round j of the step; the job agrees on how the step
 * ended (a fault anywhere stops every rank; an interrupt anywhere stops them after the step);
 * then rank 0 adds the rounds to the film in round order, its own first and then each other
 * rank's sums as it receives them, and checkpoints. The film thus gets the additions one
 * process makes, in its order: the same bytes. A round that ran out of device memory, and
 * every round after it in the step, is left out; the plan from it on shrinks as one process's
 * does. One process is the case of one rank: one round a step, no message. */
gb_status gb_gbgi_render(const gb_tracer *tr, const gb_render_opts *o, const gb_gbgi_opts *g, gb_film *film,
                         gb_render_stats *rs, gb_gbgi_stats *gs)
{
    const gb_scene *sc = tr->scene;
    const int rank = gb_dist_rank();
    const uint32_t ranks = (uint32_t)gb_dist_size();
    gb_status st = GB_OK;
    gb_progress prog;
    gb_progress_init(&prog, "gbgi", o->quiet || rank != 0);
    size_t npx = (size_t)o->width * o->height;
    double *sums = gb_malloc_array(npx * 3, sizeof(double));
    /* Rows 0..H-1: the records of each image row; H..2H-1: its camera-only records (--aa). */
    gb_records *rows = gb_calloc(2 * (size_t)o->height, sizeof(gb_records));
    round_plan *plan = gb_calloc(ranks, sizeof *plan);
    gb_records rec = {0}, qrec = {0};
    const uint32_t aa = g->aa ? g->aa : 1u;
    gb_samples smp = {0};
    gb_gbgi_device *dev = NULL;
    plan_state ps;
    memset(&ps, 0, sizeof ps);
    memset(gs, 0, sizeof *gs);
    snprintf(gs->device, sizeof gs->device, "host");
    gs->bytes_per_record = 76; /* host: floats throughout */
    uint64_t peak_host = 0, last_slices = 0;
    int first = 1, rebase = 1;
    ps.t0 = gb_time_now();
    if (!sums || !rows || !plan) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for a %dx%d film", o->width, o->height);
        goto setup;
    }
    ps.budget = g->mem_budget ? g->mem_budget : host_memory_bytes() / 4;
    double tb0 = gb_time_now();
    if (!g->host_only) {
        const char *spec = g->device ? g->device : getenv("GBGI_DEVICE");
        gb_progress_phase(&prog, "building the device programs (cached for later runs)");
        st = gb_gbgi_device_create(sc, g->device, &dev);
        gb_progress_phase(&prog, NULL);
        if ((st == GB_NO_PLATFORM || st == GB_NO_DEVICE) && !(spec && *spec)) {
            /* No OpenCL at all and none asked for: the host reference renders the same image
             * (tests/test_gbgi_cl.c), only slower. An explicit --device stays an error. */
            gb_warnf("gbgi: no OpenCL device; running the graph stages on the host (install pocl-opencl-icd "
                     "or a GPU driver for the device path)");
            st = GB_OK;
        } else if (st) {
            goto setup;
        }
    }
    if (dev) {
        gs->build_seconds = gb_time_now() - tb0;
        snprintf(gs->device, sizeof gs->device, "%s", gb_gbgi_device_name(dev));
        /* On the device a record takes 64 bytes (eb, tb as halves). */
        gs->bytes_per_record = 64;
        uint64_t max_alloc = 0, mem = gb_gbgi_device_memory(dev, &max_alloc);
        /* Default budget: also at most half the device's memory, and no buffer above its
         * largest allocation (the biggest per-record buffer is 16 bytes a record, the
         * per-sample BSDF 48 bytes a sample; bytes_per_sample below covers both). */
        if (!g->mem_budget && mem / 2 < ps.budget)
            ps.budget = mem / 2;
        if (max_alloc && ps.budget > max_alloc * 2)
            ps.budget = max_alloc * 2;
    }
    ps.total = o->spp ? o->spp : (o->time_limit > 0.0 ? UINT32_MAX : 64u);
    ps.voxel_px = g->voxel_px > 0.0f ? g->voxel_px : gb_gbgi_auto_voxel_px(ps.total);
    /* 4 records per sample until the pilot has measured them. */
    ps.recs_per_sample = 4.0;
    if (rank == 0 && g->resume && g->checkpoint)
        st = load_checkpoint(o, g, &ps, film);
setup:
    /* Every rank plans with the same figures: the smallest budget, and a device's bytes when
     * any rank has one. */
    {
        uint64_t lim[2] = {ps.budget, dev ? 0u : 1u};
        gb_dist_allreduce_u64(lim, 2, GB_DIST_MIN);
        ps.budget = lim[0];
        ps.any_device = lim[1] == 0u;
    }
    if ((st = gb_dist_agree(st)))
        goto done;
    ps.t0 = gb_time_now();
    for (;;) {
        step_header hd = {0, GB_OK};
        if (rank == 0) {
            if (st) /* the checkpoint could not be written */
                hd.stop = st;
            else if (gb_interrupted())
                /* Rounds are the unit of work: everything finished is in the film and in the
                 * checkpoint, so --resume continues from here. */
                hd.stop = GB_INTERRUPTED;
            else if (!(o->time_limit > 0.0 && gb_time_now() - ps.t0 >= o->time_limit))
                hd.count = plan_step(o, g, &ps, npx, aa, ranks, plan);
        }
        gb_dist_bcast(&hd, sizeof hd);
        if (hd.count == 0) {
            st = (gb_status)hd.stop;
            if (rank != 0 && st != GB_OK && st != GB_INTERRUPTED)
                st = GB_PEER; /* rank 0's fault, which it logged */
            break;
        }
        gb_dist_bcast(plan, hd.count * sizeof *plan);
        const round_plan *mine = (uint32_t)rank < hd.count ? &plan[rank] : NULL;
        round_result res = {0};
        uint64_t oom_round = UINT64_MAX;
        gb_status rst = GB_OK;
        if (mine) {
            rst = render_round(tr, o, g, dev, mine, rows, &rec, &qrec, &smp, sums, &prog, first, rs, gs, &res);
            first = 0;
            /* Test hook: GBGI_OOM_ABOVE_SPP=s ends every round of more than s spp as a device
             * out of memory would (a device of that size, on any machine), so that the
             * shrink can be tested. */
            if (!rst && mine->spp > hook_round("GBGI_OOM_ABOVE_SPP"))
                rst = GB_DEVICE_OOM;
            if (rst == GB_DEVICE_OOM && mine->spp > 1 && !g->round_spp) {
                /* DESIGN §7: halve the round and try again; nothing of this round is kept. */
                oom_round = mine->round;
                rst = GB_OK;
            }
            /* Test hook: GBGI_KILL_AT_ROUND=k kills the process that renders round k
             * (SIGKILL, as a node failure or the OOM killer would) once the round is done
             * and before it reaches the film, so that a lost rank can be tested. */
            if (mine->round == hook_round("GBGI_KILL_AT_ROUND"))
                raise(SIGKILL);
        }
        double tw = gb_time_now();
        gb_status verdict = gb_dist_agree(rst ? rst : (gb_interrupted() ? GB_INTERRUPTED : GB_OK));
        if (verdict != GB_OK && verdict != GB_INTERRUPTED) {
            st = verdict;
            break;
        }
        uint64_t agreed[2] = {oom_round, rs->rays};
        gb_dist_allreduce_u64(agreed, 1, GB_DIST_MIN);
        gb_dist_allreduce_u64(agreed + 1, 1, GB_DIST_SUM);
        double td = gb_time_now();
        gs->wait_seconds += td - tw;
        /* The rounds before the first that ran out of memory go into the film, in order. */
        uint32_t kept = 0;
        while (kept < hd.count && plan[kept].round < agreed[0])
            kept++;
        for (uint32_t j = 0; j < kept; j++) {
            if (rank == 0) {
                if (j > 0)
                    gb_dist_recv_f64((int)j, (int)(plan[j].round & 0x7fffu), sums, npx * 3);
                gb_film_add_sums(film, sums, plan[j].spp);
            } else if ((uint32_t)rank == j) {
                gb_dist_send_f64(0, (int)(plan[j].round & 0x7fffu), sums, npx * 3);
            }
        }
        if (mine && mine->round < agreed[0]) {
            gs->records += res.records;
            gs->voxels += res.voxels;
            gs->edges += res.edges;
            gs->nodes += res.nodes;
            last_slices = ((uint64_t)(mine->round + 1u) << 32) | res.slices;
            uint64_t host_bytes = res.records * GB_BYTES_PER_RECORD_ROUND + res.queries * GB_BYTES_PER_QUERY +
                                  res.samples * GB_BYTES_PER_SAMPLE + npx * 3 * sizeof(double) * 2;
            if (host_bytes > peak_host)
                peak_host = host_bytes;
        }
        double te = gb_time_now();
        gs->reduce_seconds += te - td;
        if (rank == 0) {
            uint32_t widest = 0;
            for (uint32_t j = 0; j < kept; j++)
                if (plan[j].spp > widest)
                    widest = plan[j].spp;
            if (kept && plan[0].pilot && res.samples) /* rank 0 rendered it */
                ps.recs_per_sample = (double)res.records * aa / (double)res.samples; /* per path sample */
            if (kept) {
                ps.round = plan[kept - 1].round + 1u;
                ps.done = plan[kept - 1].s_base + plan[kept - 1].spp;
                ps.voxel_px = plan[kept - 1].voxel_px_next;
            }
            if (kept < hd.count) {
                uint32_t spp = plan[kept].spp;
                gb_warnf("gbgi: device out of memory at %u spp per round; retrying with %u", spp, spp / 2);
                ps.budget_shrink = spp / 2;
            }
            /* The step lasted as long as its largest round: --time measures that. */
            ps.crit_spp += widest;
            if (kept && g->checkpoint)
                st = save_checkpoint(o, g, &ps, film); /* a fault stops the job at the next step */
            /* Test hook: GBGI_STOP_AFTER_ROUNDS=k behaves as a SIGINT arriving during round k, so
             * that interruption and --resume can be tested without racing a signal. */
            uint32_t stop = hook_round("GBGI_STOP_AFTER_ROUNDS");
            if (stop != UINT32_MAX && ps.round >= stop)
                gb_interrupt_request(1);
            double tf = gb_time_now();
            gs->stage[GB_STAGE_FILM] += tf - td;
            double el = tf - ps.t0;
            ps.per_spp = el / (ps.crit_spp > 0.0 ? ps.crit_spp : 1.0);
            if (rebase && kept) { /* the first round's kernel compiles do not predict the rest */
                gb_progress_rebase(&prog, ps.done);
                rebase = 0;
            }
            gb_progress_update(&prog, ps.done,
                               o->time_limit > 0.0 ? ps.done + (double)ranks * (o->time_limit - el) / ps.per_spp
                                                   : ps.total,
                               agreed[1], (int)ps.round, 0);
        }
        if (verdict == GB_INTERRUPTED) {
            st = GB_INTERRUPTED;
            break;
        }
    }
done:
    gb_progress_finish(&prog);
    if (dev) {
        gs->peak_device_bytes = gb_gbgi_device_peak_bytes(dev);
        gb_gbgi_device_destroy(dev);
    }
    {
        /* The job's figures for rank 0's stats: counts summed, peaks and the last round's
         * slices from whichever rank has them. */
        uint64_t sum[6] = {gs->records, gs->voxels, gs->edges, gs->nodes, rs->rays, rs->nonfinite};
        uint64_t max[3] = {gs->peak_device_bytes, peak_host, last_slices};
        gb_dist_allreduce_u64(sum, 6, GB_DIST_SUM);
        gb_dist_allreduce_u64(max, 3, GB_DIST_MAX);
        gs->records = sum[0];
        gs->voxels = sum[1];
        gs->edges = sum[2];
        gs->nodes = sum[3];
        rs->rays = sum[4];
        rs->nonfinite = sum[5];
        gs->peak_device_bytes = max[0];
        gs->peak_host_bytes = max[1];
        gs->slices = (uint32_t)max[2];
    }
    gs->rounds = ps.round;
    rs->spp = ps.done;
    rs->seconds = gb_time_now() - ps.t0;
    if (rows)
        for (int y = 0; y < 2 * o->height; y++)
            gb_records_free(&rows[y]);
    gb_free(rows);
    gb_free(plan);
    gb_records_free(&rec);
    gb_records_free(&qrec);
    gb_samples_free(&smp);
    gb_free(sums);
    return st;
}
