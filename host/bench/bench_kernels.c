/* SPDX-License-Identifier: MIT */
/* `gbgi bench kernels`: items/s and effective GB/s of each graph kernel beside the device's copy
 * bandwidth, and the C + OpenMP reference on the same data and cores. Effective bytes are the
 * bytes each algorithm must move (counted per item below, beside each kernel), not the cache
 * lines the hardware moves, so a ratio near 1 means "as fast as streaming those bytes", and
 * random-access kernels (hash, lookup, sweep) are latency-bound and sit far below it. */
#include "bench/bench_kernels.h"

#include <omp.h>
#include <string.h>
#include <time.h>

#include "bench/graph_omp.h"
#include "cl/buffer.h"
#include "cl/check.h"
#include "cl/device.h"
#include "cl/graph_kernels.h"
#include "cl/launch.h"
#include "cl/program.h"
#include "common/hash.h"
#include "common/pack.h"
#include "common/rng.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"

#define BINS 4u
#define NUM_KERNELS 9

typedef struct row {
    const char *name;
    double items;
    double bytes; /* effective bytes moved */
    double dev_s, host_s;
} row;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Runs SETUP (untimed) then BODY reps+1 times, keeps the best of the last reps in OUT; the first
 * run pays PoCL's lazy per-kernel compilation and is added to first_run. BODY may goto fail. */
#define TIME_BEST(out, first_run, setup, body)                  \
    do {                                                        \
        double best_ = 1e30;                                    \
        for (int r_ = 0; r_ <= reps; r_++) {                    \
            setup;                                              \
            clFinish(ctx->queue);                               \
            double t0_ = now_s();                               \
            body;                                               \
            clFinish(ctx->queue);                               \
            double t_ = now_s() - t0_;                          \
            if (r_ == 0)                                        \
                (first_run) += t_;                              \
            else if (t_ < best_)                                \
                best_ = t_;                                     \
        }                                                       \
        (out) = best_;                                          \
    } while (0)

#define TRY(call)                        \
    do {                                 \
        if ((st = (call)) != GB_OK)      \
            goto fail;                   \
    } while (0)

#define HOST_ALLOC(p, count)                                                 \
    do {                                                                     \
        size_t c_ = (count);                                                 \
        if (!((p) = gb_malloc_array(c_ ? c_ : 1, sizeof *(p)))) {            \
            st = gb_errorf(GB_NOMEM, "bench: out of host memory");           \
            goto fail;                                                       \
        }                                                                    \
    } while (0)

static gb_status dev_alloc(gb_cl_context *ctx, size_t bytes, const void *src, cl_mem *out)
{
    gb_status st = gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, bytes, NULL, out);
    if (st == GB_OK && src)
        st = gb_cl_buffer_write(ctx, *out, bytes, src);
    return st;
}

static gb_status measure_copy(gb_cl_context *ctx, int reps, double *gbps, double *first_run)
{
    gb_status st = GB_OK;
    cl_program prog = NULL;
    cl_kernel k = NULL;
    cl_mem a = NULL, b = NULL;
    cl_uint n = 1u << 23; /* 128 MiB each way: well beyond any cache */
    float pattern = 1.0f;
    double best = 0.0;
    TRY(gb_cl_program_build(ctx, "test/bench_copy.cl", NULL, NULL, &prog));
    TRY(gb_cl_kernel_create(prog, "gb_bench_copy", &k));
    TRY(dev_alloc(ctx, (size_t)n * 16u, NULL, &a));
    TRY(dev_alloc(ctx, (size_t)n * 16u, NULL, &b));
    TRY(gb_cl_buffer_fill(ctx, a, &pattern, sizeof pattern, (size_t)n * 16u));
    GB_CL_TRY(clSetKernelArg(k, 0, sizeof a, &a), st, fail);
    GB_CL_TRY(clSetKernelArg(k, 1, sizeof b, &b), st, fail);
    GB_CL_TRY(clSetKernelArg(k, 2, sizeof n, &n), st, fail);
    TIME_BEST(best, *first_run, (void)0, TRY(gb_cl_launch(ctx, k, n, 64)));
    *gbps = 32.0 * n / best * 1e-9;
fail:
    clFinish(ctx->queue);
    gb_cl_buffer_release(ctx, &b);
    gb_cl_buffer_release(ctx, &a);
    if (k)
        clReleaseKernel(k);
    if (prog)
        clReleaseProgram(prog);
    return st;
}

static gb_status write_json(const char *path, const gb_cl_context *ctx, double copy, const row *rows, int nrows,
                            double build_s, int cached, double first_run)
{
    char tmp[4096];
    FILE *f = NULL;
    gb_status st = gb_file_create_tmp(path, tmp, sizeof tmp, &f);
    if (st)
        return st;
    fprintf(f, "{\n  \"device\": {\"name\": \"%s\", \"platform\": \"%s\", \"type\": \"%s\"},\n", ctx->info.name,
            ctx->info.platform, gb_cl_device_type_name(ctx->info.type));
    fprintf(f, "  \"copy_gbytes_per_s\": %.3f,\n", copy);
    fprintf(f, "  \"program_build_s\": %.3f,\n  \"programs_from_cache\": %d,\n  \"first_run_s\": %.3f,\n", build_s,
            cached, first_run);
    fprintf(f, "  \"kernels\": [\n");
    for (int i = 0; i < nrows; i++) {
        double gbps = rows[i].bytes / rows[i].dev_s * 1e-9;
        fprintf(f,
                "    {\"name\": \"%s\", \"n\": %.0f, \"items_per_s\": %.4g, \"gbytes_per_s\": %.3f, "
                "\"ratio_to_copy\": %.3f, \"host_reference_items_per_s\": %.4g}%s\n",
                rows[i].name, rows[i].items, rows[i].items / rows[i].dev_s, gbps, gbps / copy,
                rows[i].items / rows[i].host_s, i + 1 < nrows ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
    return gb_file_close_commit(f, tmp, path);
}

gb_status gb_bench_kernels_run(const gb_bench_kernels_opts *opts, FILE *out)
{
    gb_status st = GB_OK;
    gb_cl_context *ctx = NULL;
    gb_cl_graph *g = NULL;
    gb_cl_hash vh = {0}, eh = {0};
    cl_mem d_keys = NULL, d_slot = NULL, d_ids = NULL, d_dense = NULL, d_flags = NULL, d_scan = NULL;
    cl_mem d_src = NULL, d_dst = NULL, d_ekeys = NULL, d_eslot = NULL, d_eids = NULL, d_edense = NULL;
    cl_mem d_off = NULL, d_items = NULL, d_vals = NULL, d_sums = NULL;
    cl_mem d_esrc = NULL, d_eoff = NULL, d_eitems = NULL, d_col = NULL, d_colbin = NULL, d_w = NULL, d_x = NULL,
           d_y = NULL;
    uint64_t *keys = NULL, *table = NULL, *dense = NULL, *dev_dense = NULL, *ekeys = NULL, *etable = NULL,
             *edense = NULL;
    uint32_t *slot = NULL, *rank = NULL, *ids = NULL, *slot_ids = NULL, *scan_in = NULL,
             *scan_out = NULL, *src = NULL, *dst = NULL, *eslot = NULL, *off = NULL, *fill = NULL, *items = NULL,
             *esrc = NULL, *eoff = NULL, *eitems = NULL, *col = NULL, *colbin = NULL;
    float *vals = NULL, *sums = NULL, *w = NULL, *x = NULL, *y = NULL;
    row rows[NUM_KERNELS];
    int nrows = 0, reps = opts->reps > 0 ? opts->reps : 5;
    double first_run = 0.0, copy = 0.0;
    const uint32_t n = opts->n ? opts->n : (1u << 22);
    if (n < 1024 || n > (1u << 26))
        return gb_errorf(GB_USAGE, "bench kernels: --n must be in 1024..2^26 (got %u)", n);
    const uint32_t distinct = n / 2u;
    uint32_t cap = 1, ecap = 1;
    while (cap < 2u * distinct)
        cap <<= 1;
    while (ecap < 2u * n)
        ecap <<= 1;

    double t_start = now_s();
    TRY(gb_cl_context_create(opts->device, &ctx));
    TRY(gb_cl_graph_create(ctx, opts->local_size, NULL, &g));
    double build_s = now_s() - t_start;
    fprintf(out, "device %u:%u: %s (%s, %s), %u CUs, %d host threads\n", ctx->info.platform_index,
            ctx->info.device_index, ctx->info.name, ctx->info.platform, gb_cl_device_type_name(ctx->info.type),
            ctx->info.compute_units, omp_get_max_threads());
    fprintf(out, "compaction: %s\n", gb_cl_graph_compaction(g) == GB_CL_COMPACT_SLOTS ? "per slot" : "in chunks");
    fprintf(out, "start: context + graph program in %.2f s (%s)\n", build_s,
            gb_cl_graph_cached_programs(g) ? "from the gbgi binary cache" : "built; PoCL serves repeats from its own cache");

    /* Data: n records over `distinct` voxel keys, each key twice, in random order. */
    HOST_ALLOC(keys, n);
    {
        uint64_t *pool = NULL;
        HOST_ALLOC(pool, distinct);
        for (uint32_t i = 0; i < distinct; i++) {
            uint64_t r = gb_mix64(i + 1u);
            pool[i] = gb_voxel_key_pack((int32_t)(r & 0x3fff) - 8192, (int32_t)((r >> 14) & 0x3fff) - 8192,
                                        (int32_t)((r >> 28) & 0x3fff) - 8192, (uint32_t)(r >> 42) & 7u,
                                        (uint32_t)(r >> 45) % 24u, (uint32_t)(r >> 50) & 63u);
        }
        for (uint32_t i = 0; i < n; i++)
            keys[i] = pool[i % distinct];
        for (uint32_t i = n; i > 1; i--) {
            uint32_t j = (uint32_t)(gb_mix64(0x51u + i) % i);
            uint64_t t = keys[i - 1];
            keys[i - 1] = keys[j];
            keys[j] = t;
        }
        gb_free(pool);
    }
    HOST_ALLOC(table, cap);
    HOST_ALLOC(rank, gb_hash_chunks(cap));
    HOST_ALLOC(slot_ids, cap);
    HOST_ALLOC(slot, n);
    HOST_ALLOC(ids, n);
    HOST_ALLOC(dense, n);
    TRY(dev_alloc(ctx, (size_t)n * 8u, keys, &d_keys));
    TRY(dev_alloc(ctx, (size_t)n * 4u, NULL, &d_slot));
    TRY(dev_alloc(ctx, (size_t)n * 4u, NULL, &d_ids));
    TRY(dev_alloc(ctx, (size_t)n * 8u, NULL, &d_dense));
    TRY(gb_cl_hash_init(g, cap, &vh));

    TRY(measure_copy(ctx, reps, &copy, &first_run));
    fprintf(out, "copy bound: %.1f GB/s (float4 copy kernel, 128 MiB each way)\n", copy);

    uint32_t nv = 0, hv = 0;
    /* voxel_insert: per key 8 B read, 4 B slot written, one 8 B table probe. */
    rows[nrows] = (row){"voxel_insert", n, 20.0 * n, 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, TRY(gb_cl_hash_clear(g, &vh)), TRY(gb_cl_hash_insert(g, &vh, d_keys, n, d_slot)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            memset(table, 0xff, (size_t)cap * 8u);
            double t0 = now_s();
            gb_omp_hash_insert(table, cap - 1u, keys, n, slot);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    /* compact: the compaction over the table's cap slots (ids NULL: the records' ids are the
     * voxel_ids row), in chunks of GB_HASH_CHUNK slots. Per slot: gb_hash_count reads the key
     * (8 B) and writes its occupancy bit; gb_hash_assign reads the bit and the key again (8 B,
     * the table being far larger than the caches) and writes the slot id (4 B); per distinct key
     * it writes the dense key (8 B); per chunk the scan of the counts moves 12 B. A cluster's
     * keys, read again while it is ranked, are in cache and not counted. items are the records
     * (n), as in the other rows, so that items/s compare with earlier builds. */
    rows[nrows] = (row){"compact", n, (20.0 + 2.0 / 8.0) * cap + 8.0 * distinct + 12.0 * gb_hash_chunks(cap), 0, 0};
    /* The compaction per slot (GPUs, GBGI_HASH_COMPACT=slots): the flag pass reads the key (8 B)
     * and writes a flag (4 B), the scan of the flags moves 12 B, the assign pass reads the key
     * and its rank and writes the slot id (16 B): 40 B a slot, and 8 B a distinct key. */
    if (gb_cl_graph_compaction(g) == GB_CL_COMPACT_SLOTS)
        rows[nrows].bytes = 40.0 * cap + 8.0 * distinct;
    {
        TIME_BEST(rows[nrows].dev_s, first_run, (void)0,
                  TRY(gb_cl_hash_compact(g, &vh, d_slot, n, NULL, d_dense, &nv)));
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            double t0 = now_s();
            hv = gb_omp_hash_compact(table, cap - 1u, rank, slot_ids, dense);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    if (nv != hv || nv != distinct) {
        st = gb_errorf(GB_OPENCL, "bench: device found %u voxels, host %u, expected %u", nv, hv, distinct);
        goto fail;
    }
    /* The ids are canonical (they depend on the keys and the capacity only): the device's and
     * the host's must be the same, which also makes the two columns time the same work. */
    HOST_ALLOC(dev_dense, nv);
    TRY(gb_cl_buffer_read(ctx, d_dense, (size_t)nv * 8u, dev_dense));
    if (memcmp(dev_dense, dense, (size_t)nv * 8u) != 0) {
        st = gb_errorf(GB_OPENCL, "bench: the device's dense voxel keys differ from the host's");
        goto fail;
    }
    /* voxel_ids: the records' ids from their slots (gb_cl_hash_ids, the last step of
     * gb_cl_hash_compact), a lookup by slot: 4 B slot read, 4 B slot id gathered, 4 B id written. */
    rows[nrows] = (row){"voxel_ids", n, 12.0 * n, 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, (void)0, TRY(gb_cl_hash_ids(g, &vh, d_slot, n, d_ids)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            double t0 = now_s();
            gb_omp_hash_ids(slot, slot_ids, n, ids);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    /* voxel_lookup: 8 B key, 8 B probe, 4 B slot id, 4 B id written. */
    rows[nrows] = (row){"voxel_lookup", n, 24.0 * n, 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, (void)0, TRY(gb_cl_hash_lookup(g, &vh, d_keys, n, d_ids)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            double t0 = now_s();
            gb_omp_hash_lookup(table, cap - 1u, slot_ids, keys, n, ids);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    TRY(gb_cl_buffer_read(ctx, d_ids, (size_t)n * 4u, ids)); /* device ids from here on */
    /* scan: reduce reads 4 B, scan reads and writes 4 B. */
    HOST_ALLOC(scan_in, n);
    HOST_ALLOC(scan_out, n);
    for (uint32_t i = 0; i < n; i++)
        scan_in[i] = (uint32_t)(gb_mix64(i) & 1u);
    TRY(dev_alloc(ctx, (size_t)n * 4u, scan_in, &d_flags));
    TRY(dev_alloc(ctx, (size_t)n * 4u, NULL, &d_scan));
    rows[nrows] = (row){"scan", n, 12.0 * n, 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, (void)0, TRY(gb_cl_scan(g, d_flags, d_scan, n, NULL)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            double t0 = now_s();
            gb_omp_scan(scan_in, scan_out, n);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    /* edge_insert: keys from (voxel of record i, voxel of its target), up to 4 targets per voxel
     * so that edges repeat; 4+4 B read, 8 B key written and read, 4 B slot, one 8 B probe. */
    HOST_ALLOC(src, n);
    HOST_ALLOC(dst, n);
    HOST_ALLOC(ekeys, n);
    HOST_ALLOC(eslot, n);
    HOST_ALLOC(etable, ecap);
    for (uint32_t i = 0; i < n; i++) {
        src[i] = ids[i];
        dst[i] = (uint32_t)(((uint64_t)ids[i] * 7u + gb_mix64(i + 3u) % 4u) % nv);
    }
    TRY(dev_alloc(ctx, (size_t)n * 4u, src, &d_src));
    TRY(dev_alloc(ctx, (size_t)n * 4u, dst, &d_dst));
    TRY(dev_alloc(ctx, (size_t)n * 8u, NULL, &d_ekeys));
    TRY(dev_alloc(ctx, (size_t)n * 4u, NULL, &d_eslot));
    TRY(dev_alloc(ctx, (size_t)n * 4u, NULL, &d_eids));
    TRY(dev_alloc(ctx, (size_t)n * 8u, NULL, &d_edense));
    TRY(gb_cl_hash_init(g, ecap, &eh));
    rows[nrows] = (row){"edge_insert", n, 36.0 * n, 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, TRY(gb_cl_hash_clear(g, &eh)),
              TRY(gb_cl_edge_keys(g, d_src, d_dst, n, d_ekeys));
              TRY(gb_cl_hash_insert(g, &eh, d_ekeys, n, d_eslot)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            memset(etable, 0xff, (size_t)ecap * 8u);
            double t0 = now_s();
            gb_omp_edge_keys(src, dst, n, ekeys);
            gb_omp_hash_insert(etable, ecap - 1u, ekeys, n, eslot);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    uint32_t ne = 0;
    TRY(gb_cl_hash_compact(g, &eh, d_eslot, n, d_eids, d_edense, &ne));
    /* csr_build of records by voxel: the bytes of its two passes (gb_cl_csr_bytes). */
    HOST_ALLOC(off, nv + 1u);
    HOST_ALLOC(fill, nv);
    HOST_ALLOC(items, n);
    TRY(dev_alloc(ctx, ((size_t)nv + 1u) * 4u, NULL, &d_off));
    TRY(dev_alloc(ctx, (size_t)n * 4u, NULL, &d_items));
    rows[nrows] = (row){"csr_build", n, gb_cl_csr_bytes(n, nv), 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, (void)0, TRY(gb_cl_csr_build(g, d_ids, n, nv, d_off, d_items, NULL)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            double t0 = now_s();
            gb_omp_csr_build(ids, n, nv, off, fill, items);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    /* segmented_sum of 4 floats per record: 4 B item id + 16 B values per record, 8 B offsets +
     * 16 B sums per voxel. */
    HOST_ALLOC(vals, (size_t)n * 4u);
    HOST_ALLOC(sums, (size_t)nv * 4u);
    for (size_t i = 0; i < (size_t)n * 4u; i++)
        vals[i] = (float)(gb_mix64(i + 11u) >> 40) * 0x1p-24f;
    TRY(dev_alloc(ctx, (size_t)n * 16u, vals, &d_vals));
    TRY(dev_alloc(ctx, (size_t)nv * 16u, NULL, &d_sums));
    rows[nrows] = (row){"segmented_sum", n, 20.0 * n + 24.0 * nv, 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, (void)0, TRY(gb_cl_segmented_sum(g, d_off, d_items, nv, d_vals, 4, d_sums)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            double t0 = now_s();
            gb_omp_segmented_sum(off, items, nv, vals, 4, sums);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }
    /* transfer_sweep over the distinct edges grouped by source voxel, BINS bins per voxel: per
     * (edge, bin) 16 B weight + 16 B gathered x, per edge 8 B col/colbin, per (voxel, bin) 16 B out. */
    HOST_ALLOC(edense, ne);
    HOST_ALLOC(esrc, ne);
    HOST_ALLOC(eoff, nv + 1u);
    HOST_ALLOC(eitems, ne);
    HOST_ALLOC(col, ne);
    HOST_ALLOC(colbin, ne);
    HOST_ALLOC(w, (size_t)ne * BINS * 4u);
    HOST_ALLOC(x, (size_t)nv * BINS * 4u);
    HOST_ALLOC(y, (size_t)nv * BINS * 4u);
    TRY(gb_cl_buffer_read(ctx, d_edense, (size_t)ne * 8u, edense));
    for (uint32_t e = 0; e < ne; e++)
        esrc[e] = gb_edge_key_src(edense[e]);
    TRY(dev_alloc(ctx, (size_t)ne * 4u, esrc, &d_esrc));
    TRY(dev_alloc(ctx, ((size_t)nv + 1u) * 4u, NULL, &d_eoff));
    TRY(dev_alloc(ctx, (size_t)ne * 4u, NULL, &d_eitems));
    TRY(gb_cl_csr_build(g, d_esrc, ne, nv, d_eoff, d_eitems, NULL));
    TRY(gb_cl_buffer_read(ctx, d_eoff, ((size_t)nv + 1u) * 4u, eoff));
    TRY(gb_cl_buffer_read(ctx, d_eitems, (size_t)ne * 4u, eitems));
    for (uint32_t k = 0; k < ne; k++) {
        col[k] = gb_edge_key_dst(edense[eitems[k]]);
        colbin[k] = (uint32_t)(gb_mix64(k + 17u) % BINS);
    }
    for (size_t i = 0; i < (size_t)ne * BINS * 4u; i++)
        w[i] = (float)(gb_mix64(i + 5u) >> 40) * 0x1p-26f;
    for (size_t i = 0; i < (size_t)nv * BINS * 4u; i++)
        x[i] = (float)(gb_mix64(i + 6u) >> 40) * 0x1p-24f;
    TRY(dev_alloc(ctx, (size_t)ne * 4u, col, &d_col));
    TRY(dev_alloc(ctx, (size_t)ne * 4u, colbin, &d_colbin));
    TRY(dev_alloc(ctx, (size_t)ne * BINS * 16u, w, &d_w));
    TRY(dev_alloc(ctx, (size_t)nv * BINS * 16u, x, &d_x));
    TRY(dev_alloc(ctx, (size_t)nv * BINS * 16u, NULL, &d_y));
    rows[nrows] = (row){"transfer_sweep", (double)ne * BINS, 32.0 * ne * BINS + 8.0 * ne * BINS + 16.0 * nv * BINS, 0, 0};
    TIME_BEST(rows[nrows].dev_s, first_run, (void)0,
              TRY(gb_cl_transfer_sweep(g, d_eoff, d_col, d_colbin, d_w, d_x, nv, BINS, d_y)));
    {
        double best = 1e30;
        for (int r = 0; r < reps; r++) {
            double t0 = now_s();
            gb_omp_transfer_sweep(eoff, col, colbin, w, x, nv, BINS, y);
            double t = now_s() - t0;
            best = t < best ? t : best;
        }
        rows[nrows++].host_s = best;
    }

    fprintf(out, "first runs (lazy kernel compiles, first touch of new buffers): %.2f s in all\n", first_run);
    fprintf(out, "n = %u records, %u voxels (table %u slots, load %.2f), %u distinct edges, %u bins, best of %d\n", n,
            nv, cap, (double)nv / cap, ne, BINS, reps);
    fprintf(out, "%-15s %11s %12s %8s %7s %14s %9s\n", "kernel", "items", "M items/s", "GB/s", "ratio", "host M items/s",
            "dev/host");
    for (int i = 0; i < nrows; i++) {
        double gbps = rows[i].bytes / rows[i].dev_s * 1e-9;
        fprintf(out, "%-15s %11.0f %12.1f %8.2f %7.2f %14.1f %9.2f\n", rows[i].name, rows[i].items,
                rows[i].items / rows[i].dev_s * 1e-6, gbps, gbps / copy, rows[i].items / rows[i].host_s * 1e-6,
                rows[i].host_s / rows[i].dev_s);
    }
    fprintf(out, "peak device memory: %.1f MiB\n", (double)ctx->bytes_peak / (1024.0 * 1024.0));
    if (opts->json_path)
        TRY(write_json(opts->json_path, ctx, copy, rows, nrows, build_s, gb_cl_graph_cached_programs(g), first_run));
fail:
    if (ctx) {
        clFinish(ctx->queue);
        cl_mem *bufs[] = {&d_keys, &d_slot, &d_ids, &d_dense, &d_flags, &d_scan, &d_src, &d_dst, &d_ekeys,
                          &d_eslot, &d_eids, &d_edense, &d_off, &d_items, &d_vals, &d_sums, &d_esrc, &d_eoff,
                          &d_eitems, &d_col, &d_colbin, &d_w, &d_x, &d_y};
        for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; i++)
            gb_cl_buffer_release(ctx, bufs[i]);
        if (g) {
            gb_cl_hash_cleanup(g, &eh);
            gb_cl_hash_cleanup(g, &vh);
        }
    }
    void *host[] = {keys, table, dense, dev_dense, ekeys, etable, edense, slot, rank, ids, slot_ids, scan_in, scan_out,
                    src, dst, eslot, off, fill, items, esrc, eoff, eitems, col, colbin, vals, sums, w, x, y};
    for (size_t i = 0; i < sizeof host / sizeof host[0]; i++)
        gb_free(host[i]);
    gb_cl_graph_destroy(g);
    gb_cl_context_destroy(ctx);
    return st;
}
