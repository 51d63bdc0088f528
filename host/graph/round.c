/* SPDX-License-Identifier: MIT */
/* gbgi rounds (DESIGN §1, §7): pass 1, graph, transfer, gather, film — repeated within a memory
 * budget, each round with its own seed, grid jitter and graph; the film is their spp-weighted
 * sum. */
#include <math.h>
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
 * very rounds the uninterrupted one would have run: round sizes depend on the records per
 * sample measured so far and on any device-memory shrink. */
typedef struct checkpoint_blob {
    uint32_t magic, round, width, height;
    uint64_t seed, spp;
    float voxel_px;
    uint32_t budget_shrink;
    double recs_per_sample;
} checkpoint_blob;

#define CHECKPOINT_MAGIC 0x67626732u /* "gbg2" */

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

gb_status gb_gbgi_render(const gb_tracer *tr, const gb_render_opts *o, const gb_gbgi_opts *g, gb_film *film,
                         gb_render_stats *rs, gb_gbgi_stats *gs)
{
    const gb_scene *sc = tr->scene;
    gb_status st = GB_OK;
    double t0 = gb_time_now();
    gb_progress prog;
    gb_progress_init(&prog, "gbgi", o->quiet);
    size_t npx = (size_t)o->width * o->height;
    double *sums = gb_malloc_array(npx * 3, sizeof(double));
    /* Rows 0..H-1: the records of each image row; H..2H-1: its camera-only records (--aa). */
    gb_records *rows = gb_calloc(2 * (size_t)o->height, sizeof(gb_records));
    gb_records rec = {0}, qrec = {0};
    const uint32_t aa = g->aa ? g->aa : 1u;
    gb_samples smp = {0};
    if (!sums || !rows) {
        gb_free(sums);
        gb_free(rows);
        return gb_errorf(GB_NOMEM, "gbgi: out of host memory for a %dx%d film", o->width, o->height);
    }
    memset(gs, 0, sizeof *gs);
    snprintf(gs->device, sizeof gs->device, "host");
    gs->bytes_per_record = 76; /* host: floats throughout */
    gb_gbgi_device *dev = NULL;
    uint32_t done = 0, round = 0;
    uint64_t budget = g->mem_budget ? g->mem_budget : host_memory_bytes() / 4;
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
            goto done;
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
        if (!g->mem_budget && mem / 2 < budget)
            budget = mem / 2;
        if (max_alloc && budget > max_alloc * 2)
            budget = max_alloc * 2;
    }
    uint32_t total_spp = o->spp ? o->spp : (o->time_limit > 0.0 ? UINT32_MAX : 64u);
    float voxel_px = g->voxel_px > 0.0f ? g->voxel_px : gb_gbgi_auto_voxel_px(total_spp);
    /* Bytes a pixel sample costs through a round, host or device (whichever is larger), given
     * the records per sample: 4 before the 1-spp pilot has measured it. */
    double recs_per_sample = 4.0;
    uint32_t budget_shrink = 0; /* after a device OOM: the largest round that is known to fit */
    if (g->resume && g->checkpoint) {
        checkpoint_blob cb;
        if ((st = gb_film_load(film, g->checkpoint, &cb, sizeof cb)))
            goto done;
        if (cb.magic != CHECKPOINT_MAGIC || cb.width != (uint32_t)o->width || cb.height != (uint32_t)o->height ||
            cb.seed != o->seed) {
            st = gb_errorf(GB_USAGE, "%s: checkpoint does not belong to this render (size or seed differ)",
                           g->checkpoint);
            goto done;
        }
        round = cb.round;
        done = (uint32_t)cb.spp;
        voxel_px = cb.voxel_px;
        budget_shrink = cb.budget_shrink;
        recs_per_sample = cb.recs_per_sample;
        gb_infof("gbgi: resuming from %s after round %u (%u spp)", g->checkpoint, round, done);
    }
    /* Bytes per path sample (with its aa − 1 camera-only samples) at r records per path. */
#define BYTES_PER_SAMPLE(r)                                                                                  \
    fmax((double)aa * GB_BYTES_PER_SAMPLE + (double)(aa - 1u) * GB_BYTES_PER_QUERY +                      \
             (r) * GB_BYTES_PER_RECORD_ROUND,                                                                \
         dev ? (double)aa * GB_DEVICE_BYTES_PER_SAMPLE + (double)(aa - 1u) * GB_DEVICE_BYTES_PER_QUERY +     \
                   (r) * GB_DEVICE_BYTES_PER_RECORD                                                          \
             : 0.0)
    t0 = gb_time_now();
    double per_spp = 0.0;
    while (done < total_spp) {
        if (gb_interrupted()) {
            /* Rounds are the unit of work: everything finished is in the film and in the
             * checkpoint, so --resume continues from here. */
            st = GB_INTERRUPTED;
            goto done;
        }
        double el = gb_time_now() - t0;
        if (o->time_limit > 0.0 && el >= o->time_limit)
            break;
        /* Round size: gb_gbgi_round_spp (what the budget holds, at most a working set of
         * GB_ROUND_TARGET_BYTES; budget_shrink after a device OOM, which only default-sized
         * rounds retry), or --round-spp. The first round is a 1-spp pilot that measures
         * the records per sample (DESIGN §7), unless the whole render fits in half the budget
         * even at 16 records per sample (4× the usual): then the pilot's fixed cost (a round's
         * launches and transfers) buys nothing. With --time the pilot also measures speed. */
        /* Records per sample vary from round to round (Russian roulette from --rr-depth makes
         * path lengths geometric; a 1-spp pilot of a small image measures them to a few per
         * cent): rounds are sized for 15% more than measured so that they stay in the budget. */
        int pilot = round == 0 && !g->round_spp;
        if (pilot && o->time_limit <= 0.0 &&
            BYTES_PER_SAMPLE(16.0) * (double)npx * (double)(total_spp - done) <= 0.5 * (double)budget)
            pilot = 0;
        uint32_t spp_r = pilot ? 1u
                               : (g->round_spp ? g->round_spp
                                               : gb_gbgi_round_spp(total_spp - done,
                                                                   BYTES_PER_SAMPLE(1.15 * recs_per_sample) * (double)npx,
                                                                   budget, budget_shrink, o->time_limit <= 0.0));
        if (spp_r > total_spp - done) /* an explicit --round-spp larger than what is left */
            spp_r = total_spp - done;
        if (o->time_limit > 0.0 && per_spp > 0.0) {
            double left = o->time_limit - el;
            uint32_t t_fit = (uint32_t)fmax(1.0, left / per_spp);
            if (spp_r > t_fit)
                spp_r = t_fit;
        }
        uint64_t seed_r = gb_mix64(o->seed * 0x9e3779b97f4a7c15ull + round + 1);
        gb_graph gr = {0};
        gb_gbgi_params grid;
        memset(&grid, 0, sizeof grid);
        double tr0 = gb_time_now(), ta;
        for (size_t i = 0; i < npx * 3; i++)
            sums[i] = 0.0;
        if (!(g->voxel_px > 0.0f) && !g->progressive && total_spp == UINT32_MAX)
            voxel_px = gb_gbgi_auto_voxel_px(done + spp_r); /* --time: by the samples so far */
        grid_init(&grid, tr, o, voxel_px, seed_r);
        grid.flags = (g->exact_gather ? GB_GBGI_EXACT_GATHER : 0u) | (g->box_filter ? GB_GBGI_BOX_FILTER : 0u) |
                     (g->sharp_indirect ? GB_GBGI_SHARP_INDIRECT : 0u) | (g->no_ring ? GB_GBGI_NO_RING : 0u);
        grid.refine = g->refine;
        grid.ring_z2 = g->progressive ? GB_GBGI_RING_Z2 / (float)(round + 1)
                                      : gb_gbgi_ring_z2(spp_r, done + spp_r);
        st = gb_gbgi_pass1(tr, o, g, seed_r, done, spp_r, rows, dev ? NULL : &rec, dev ? NULL : &qrec, &smp, sums, &rs->rays,
                           &rs->nonfinite);
        ta = gb_time_now();
        gs->stage[GB_STAGE_PASS1] += ta - tr0;
        uint64_t nrec = 0; /* this round's records (rec holds them only for the host reference) */
        for (int y = 0; y < o->height; y++)
            nrec += rows[y].count;
        uint32_t max_slices = o->max_depth > 2 ? (uint32_t)(o->max_depth - 2) : 0u;
        uint32_t slices = 0, nvox = 0, nedge = 0, nnode = 0;
        if (!st && dev) {
            grid.spp = spp_r * aa; /* samples per pixel: sample j is pixel j / spp */
            grid.aa = aa;
            grid.gather_m = g->gather;
            grid.seed_lo = (uint32_t)seed_r;
            grid.seed_hi = (uint32_t)(seed_r >> 32);
            gb_gbgi_round_stats drs;
            /* A process's first round launches every kernel for the first time: PoCL compiles
             * each one then (seconds, cold), a GPU driver may too. */
            if (round == 0)
                gb_progress_phase(&prog, "first round: the kernels compile on first use (cached for later runs)");
            st = gb_gbgi_device_round(dev, rows, rows + o->height, (uint32_t)o->height, &smp, grid, max_slices, sums,
                                      &drs);
            gb_progress_phase(&prog, NULL);
            for (int k = 0; k < GB_STAGE_COUNT; k++)
                gs->stage[k] += drs.stage[k];
            slices = drs.slices;
            rs->nonfinite += drs.nonfinite;
            nvox = drs.voxels;
            nedge = drs.edges;
            nnode = drs.nodes;
            if (st == GB_DEVICE_OOM && spp_r > 1 && !g->round_spp) {
                /* DESIGN §7: halve the round and try again; nothing of this round is kept. */
                gb_warnf("gbgi: device out of memory at %u spp per round; retrying with %u", spp_r, spp_r / 2);
                budget_shrink = spp_r / 2;
                st = GB_OK;
                continue;
            }
        } else if (!st) {
            st = gb_graph_build_host(sc, &rec, grid, &gr);
            double tb = gb_time_now();
            gs->stage[GB_STAGE_VOXELS] += tb - ta;
            if (!st)
                slices = gb_graph_transfer_host(&gr, max_slices);
            double tc = gb_time_now();
            gs->stage[GB_STAGE_TRANSFER] += tc - tb;
            if (!st)
                rs->nonfinite += gb_graph_gather_host(sc, &rec, &qrec, &smp, &gr, grid, g->gather, seed_r, spp_r * aa, aa,
                                                      g->exact_gather, sums);
            gs->stage[GB_STAGE_GATHER] += gb_time_now() - tc;
            nvox = gr.num_voxels;
            nedge = gr.num_edges;
            nnode = gr.num_nodes;
        }
        double td = gb_time_now();
        if (!st) {
            if (aa > 1u) /* sums hold spp_r·aa camera samples per pixel: their mean, spp_r-weighted */
                for (size_t i = 0; i < npx * 3; i++)
                    sums[i] /= (double)aa;
            gb_film_add_sums(film, sums, spp_r);
            gs->records += nrec;
            gs->voxels += nvox;
            gs->edges += nedge;
            gs->nodes += nnode;
            gs->slices = slices;
            uint64_t nq = 0;
            for (int y = 0; y < o->height; y++)
                nq += rows[o->height + y].count;
            uint64_t host_bytes = nrec * GB_BYTES_PER_RECORD_ROUND + nq * GB_BYTES_PER_QUERY +
                                  (uint64_t)smp.count * GB_BYTES_PER_SAMPLE + npx * 3 * sizeof(double) * 2;
            if (host_bytes > gs->peak_host_bytes)
                gs->peak_host_bytes = host_bytes;
            if (smp.count)
                recs_per_sample = (double)nrec * aa / smp.count; /* per path sample */
        }
        gb_graph_free(&gr);
        if (st)
            goto done;
        done += spp_r;
        round++;
        if (g->progressive) {
            /* Progressive photon mapping's radius rule (Hachisuka et al. 2008) with α = 2/3:
             * h²_{i+1} = h²_i (i + α)/(i + 1). The voxel scale shrinks like i^(-1/6), slowly
             * enough that samples per voxel still grow and bias falls to zero. */
            voxel_px *= sqrtf(((float)round - 1.0f + 2.0f / 3.0f) / (float)round);
        }
        if (g->checkpoint) {
            checkpoint_blob cb;
            memset(&cb, 0, sizeof cb);
            cb.magic = CHECKPOINT_MAGIC;
            cb.round = round;
            cb.width = (uint32_t)o->width;
            cb.height = (uint32_t)o->height;
            cb.seed = o->seed;
            cb.spp = done;
            cb.voxel_px = voxel_px;
            cb.budget_shrink = budget_shrink;
            cb.recs_per_sample = recs_per_sample;
            if ((st = gb_film_save(film, g->checkpoint, &cb, sizeof cb)))
                goto done;
        }
        double te = gb_time_now();
        gs->stage[GB_STAGE_FILM] += te - td;
        /* Test hook: GBGI_STOP_AFTER_ROUNDS=k behaves as a SIGINT arriving during round k, so
         * that interruption and --resume can be tested without racing a signal. */
        const char *stop = getenv("GBGI_STOP_AFTER_ROUNDS");
        if (stop && *stop && round >= (uint32_t)strtoul(stop, NULL, 10))
            gb_interrupt_request(1);
        per_spp = (te - t0) / (double)(done ? done : 1);
        if (round == 1) /* the first round's kernel compiles do not predict the rest */
            gb_progress_rebase(&prog, done);
        gb_progress_update(&prog, done, o->time_limit > 0.0 ? done + (o->time_limit - (te - t0)) / per_spp : total_spp,
                           rs->rays, (int)round, 0);
    }
done:
    gb_progress_finish(&prog);
    if (dev) {
        gs->peak_device_bytes = gb_gbgi_device_peak_bytes(dev);
        gb_gbgi_device_destroy(dev);
    }
    gs->rounds = round;
    rs->spp = done;
    rs->seconds = gb_time_now() - t0;
    for (int y = 0; y < 2 * o->height; y++)
        gb_records_free(&rows[y]);
    gb_free(rows);
    gb_records_free(&rec);
    gb_records_free(&qrec);
    gb_samples_free(&smp);
    gb_free(sums);
    return st;
}
