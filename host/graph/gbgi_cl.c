/* SPDX-License-Identifier: MIT */
/* A gbgi round's graph stages on the OpenCL device (DESIGN §4–§6). */
#include "graph/gbgi_cl.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cl/buffer.h"
#include "cl/check.h"
#include "cl/graph_kernels.h"
#include "cl/launch.h"
#include "cl/program.h"
#include "common/layout.h"
#include "common/pack.h"
#include "core/alloc.h"
#include "core/log.h"
#include "core/progress.h"


/* Work-group size of every launch: 64 (PoCL wants ≥ 64 for streaming kernels, DEPENDENCIES.md),
 * or GBGI_LOCAL_SIZE (a power of two, 1..256) so that tests can show that no result depends
 * on it. */
static uint32_t local_size_setting(void)
{
    const char *e = getenv("GBGI_LOCAL_SIZE");
    unsigned long v = e && *e ? strtoul(e, NULL, 10) : 64ul;
    return (v >= 1 && v <= 256 && (v & (v - 1)) == 0) ? (uint32_t)v : 64u;
}

enum { K_KEYS, K_INFO, K_REC_NODE, K_EDGE_LAYOUT, K_NODE_VOXEL, K_WEIGHTS, K_TRANSFER, K_GATHER,
       K_ROW_CLAMP, K_IRRADIANCE, K_SMOOTH, K_PERMUTE, K_REFINE_COUNT, K_REFINE_FLAGS, K_REFINE_KEYS, K_COVER, K_COUNT };
static const char *const kernel_names[K_COUNT] = {
    "gb_gbgi_keys",     "gb_gbgi_voxel_info", "gb_gbgi_rec_node",     "gb_gbgi_edge_layout", "gb_gbgi_node_voxel",
    "gb_gbgi_weights",  "gb_gbgi_transfer",   "gb_gbgi_gather",      "gb_gbgi_row_clamp",
    "gb_gbgi_irradiance", "gb_gbgi_smooth", "gb_gbgi_permute", "gb_gbgi_refine_count", "gb_gbgi_refine_flags", "gb_gbgi_refine_keys", "gb_gbgi_cover"};

/* Buffers of one round. They are kept in a pool between rounds (rounds are alike in size, and
 * fresh buffers cost page faults on PoCL, where device memory is host memory). */
enum {
    B_POS, B_NOCT, B_WOOCT, B_MAT, B_ALB, B_WLOCT, B_LL, B_WBOCT, B_INVQB, B_EBTB, B_VOXALB,
    B_PWL, B_PLL, B_PWB, B_PIQB, B_PEBTB, B_PNODE, B_PEDGE, B_PN,
    B_FIRST, B_CHAIN, B_SBSDF,
    B_KEYS, B_RECVOX, B_VKEYS, B_VOXOFF, B_VOXRECS, B_VOXN, B_VOXO, B_VOXK, B_VOXNB, B_NODEOFF,
    B_RECNODE, B_EKEYS, B_RECEDGE, B_DEKEYS, B_ESRC, B_EOFF, B_ELIST, B_POSDST, B_POSWN, B_EDGEPOS, B_WOFF,
    B_NODEVOX, B_W, B_D, B_L, B_X, B_Y, B_PART, B_OUT, B_STATUS, B_G, B_GI, B_GS, B_GC, B_GE,
    B_QPOS, B_QNOCT, B_QWOOCT, B_QMAT, B_QKEYS, B_QVOX, B_ROCT, B_RCNT, B_RSPLIT, B_RSTAT, B_COUNT
};

struct gb_gbgi_device {
    gb_cl_context *ctx;
    gb_cl_graph *graph;
    cl_program program;
    cl_kernel k[K_COUNT];
    cl_mem materials;
    uint32_t num_materials;
    uint32_t local;           /* work-group size */
    cl_mem pool[B_COUNT];     /* buffers kept from the previous round */
    size_t pool_size[B_COUNT];
    size_t size[B_COUNT];     /* sizes of the current round's buffers */
    gb_cl_hash vh, eh;        /* voxel and edge tables, kept between rounds */
    uint32_t last_voxels, last_edges, last_records; /* the previous round's counts: table sizes */
};

uint16_t gb_half_from_float(float f)
{
    uint32_t x;
    memcpy(&x, &f, 4);
    uint32_t sign = (x >> 16) & 0x8000u, mant = x & 0x7fffffu;
    int exp = (int)((x >> 23) & 0xffu);
    if (exp == 255)
        return (uint16_t)(sign | 0x7c00u | (mant ? 0x200u : 0u));
    int e = exp - 127 + 15;
    if (e >= 31)
        return (uint16_t)(sign | 0x7c00u);
    if (e <= 0) {
        if (e < -10)
            return (uint16_t)sign;
        mant |= 0x800000u;
        uint32_t shift = (uint32_t)(14 - e);
        uint32_t h = mant >> shift, rem = mant & ((1u << shift) - 1u), half = 1u << (shift - 1u);
        if (rem > half || (rem == half && (h & 1u)))
            h++;
        return (uint16_t)(sign | h);
    }
    uint32_t h = ((uint32_t)e << 10) | (mant >> 13), rem = mant & 0x1fffu;
    if (rem > 0x1000u || (rem == 0x1000u && (h & 1u)))
        h++; /* may carry into the exponent, which is the right rounding (up to inf) */
    return (uint16_t)(sign | h);
}

float gb_half_to_float(uint16_t h)
{
    uint32_t sign = (uint32_t)(h & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu, x;
    if (e == 0) {
        if (m == 0)
            x = sign;
        else {
            float f = ldexpf((float)m, -24);
            memcpy(&x, &f, 4);
            x |= sign;
        }
    } else if (e == 31)
        x = sign | 0x7f800000u | (m << 13);
    else
        x = sign | ((e + 112u) << 23) | (m << 13);
    float f;
    memcpy(&f, &x, 4);
    return f;
}

static int scene_lambert_only(const gb_scene *sc)
{
    for (uint32_t m = 0; m < sc->num_materials; m++) {
        const gb_material *mat = &sc->materials[m];
        if (mat->metallic > 0.0f || mat->transmission > 0.0f || mat->specular > 0.0f || mat->clearcoat > 0.0f)
            return 0;
    }
    return 1;
}

gb_status gb_gbgi_device_create(const gb_scene *sc, const char *spec, gb_gbgi_device **out)
{
    *out = NULL;
    gb_gbgi_device *dev = gb_calloc(1, sizeof *dev);
    if (!dev)
        return gb_errorf(GB_NOMEM, "gbgi: out of host memory");
    gb_status st = gb_cl_context_create(spec, &dev->ctx);
    if (st)
        goto fail;
    dev->local = local_size_setting();
    /* One program: gbgi/gbgi.cl includes the round's stages and the graph kernels (graph/graph.cl). */
    const char *opts = scene_lambert_only(sc) ? "-DGB_LAMBERT_ONLY" : NULL;
    if ((st = gb_cl_program_build(dev->ctx, "gbgi/gbgi.cl", opts, NULL, &dev->program)))
        goto fail;
    if ((st = gb_cl_graph_create_in(dev->ctx, dev->local, dev->program, &dev->graph)))
        goto fail;
    for (int i = 0; i < K_COUNT; i++)
        if ((st = gb_cl_kernel_create(dev->program, kernel_names[i], &dev->k[i])))
            goto fail;
    dev->num_materials = sc->num_materials;
    if ((st = gb_cl_buffer_create(dev->ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                                  sizeof(gb_material) * (sc->num_materials ? sc->num_materials : 1),
                                  (void *)sc->materials, &dev->materials)))
        goto fail;
    *out = dev;
    return GB_OK;
fail:
    gb_gbgi_device_destroy(dev);
    return st;
}

void gb_gbgi_device_destroy(gb_gbgi_device *dev)
{
    if (!dev)
        return;
    for (int i = 0; i < K_COUNT; i++)
        if (dev->k[i])
            clReleaseKernel(dev->k[i]);
    if (dev->program)
        clReleaseProgram(dev->program);
    if (dev->graph) {
        gb_cl_hash_cleanup(dev->graph, &dev->vh);
        gb_cl_hash_cleanup(dev->graph, &dev->eh);
    }
    if (dev->ctx) {
        gb_cl_buffer_release(dev->ctx, &dev->materials);
        for (int i = 0; i < B_COUNT; i++)
            gb_cl_buffer_release(dev->ctx, &dev->pool[i]);
    }
    gb_cl_graph_destroy(dev->graph);
    gb_cl_context_destroy(dev->ctx);
    gb_free(dev);
}

const char *gb_gbgi_device_name(const gb_gbgi_device *dev) { return dev->ctx->info.name; }

uint64_t gb_gbgi_device_memory(const gb_gbgi_device *dev, uint64_t *max_alloc)
{
    if (max_alloc)
        *max_alloc = dev->ctx->info.max_alloc_bytes;
    return dev->ctx->info.global_mem_bytes;
}

uint64_t gb_gbgi_device_peak_bytes(const gb_gbgi_device *dev) { return dev->ctx->bytes_peak; }

/* Sets kernel arguments in order; on failure logs and jumps. */
typedef struct arg_list {
    cl_kernel k;
    cl_uint n;
    cl_int err;
} arg_list;

static void arg(arg_list *a, size_t size, const void *value)
{
    if (a->err == CL_SUCCESS)
        a->err = clSetKernelArg(a->k, a->n, size, value);
    a->n++;
}
/* Sets the next kernel arguments to the given buffers, in order. */
static void arg_mems(arg_list *a, int n, const cl_mem *m)
{
    for (int i = 0; i < n; i++)
        arg(a, sizeof(cl_mem), &m[i]);
}
#define ARGS(a, ...) arg_mems((a), (int)(sizeof((cl_mem[]){__VA_ARGS__}) / sizeof(cl_mem)), (cl_mem[]){__VA_ARGS__})

static gb_status launch(gb_gbgi_device *dev, cl_kernel k, uint32_t n, const char *name)
{
    gb_status st = gb_cl_launch(dev->ctx, k, n, dev->local);
    if (st)
        gb_errorf(st, "gbgi: kernel %s failed", name);
    return st;
}

static gb_status finish(gb_gbgi_device *dev)
{
    gb_status st = GB_OK;
    GB_CL_TRY(clFinish(dev->ctx->queue), st, fail);
fail:
    return st;
}

/* Makes buffer i of the round (b[i]) of at least bytes, from the pool when the kept one is
 * large enough, filled from src when given. */
static gb_status mk(gb_gbgi_device *dev, cl_mem *b, int i, size_t bytes, const void *src)
{
    bytes = bytes ? bytes : 4;
    if (dev->pool[i] && dev->pool_size[i] >= bytes) {
        b[i] = dev->pool[i];
        dev->size[i] = dev->pool_size[i];
        dev->pool[i] = NULL;
        return src ? gb_cl_buffer_write(dev->ctx, b[i], bytes, src) : GB_OK;
    }
    /* Too small: give it back before growing, by an eighth more than asked, so that the rounds
     * after (a few per cent apart in records) fit in it. Fresh memory costs page faults, which
     * on PoCL (device memory is host memory) are dearer than a pass over the buffer. */
    size_t alloc = bytes;
    if (dev->pool[i]) {
        gb_cl_buffer_release(dev->ctx, &dev->pool[i]);
        if (bytes + bytes / 8u <= dev->ctx->info.max_alloc_bytes)
            alloc = bytes + bytes / 8u;
    }
    /* Huge pages for the round's buffers: written once per round, faulted in 2 MiB at a time. */
    cl_mem_flags fl = CL_MEM_READ_WRITE | GB_CL_MEM_HUGE | (src && alloc == bytes ? CL_MEM_COPY_HOST_PTR : 0);
    dev->size[i] = alloc;
    gb_status st = gb_cl_buffer_create(dev->ctx, fl, alloc, alloc == bytes ? (void *)src : NULL, &b[i]);
    if (st == GB_OK && src && alloc != bytes) /* larger than src: written on its own */
        st = gb_cl_buffer_write(dev->ctx, b[i], bytes, src);
    return st;
}

/* offsets[0..n] = exclusive prefix sum of counts[0..n), so that offsets[n] is the total (read
 * back into *total). counts must have room for n + 1 entries: the last is set to 0. */
static gb_status offsets_from_counts(gb_gbgi_device *dev, cl_mem counts, uint32_t n, cl_mem offsets, uint32_t *total)
{
    gb_status st = GB_OK;
    uint32_t zero = 0;
    GB_CL_TRY(clEnqueueFillBuffer(dev->ctx->queue, counts, &zero, 4, 4 * (size_t)n, 4, 0, NULL, NULL), st, fail);
    st = gb_cl_scan(dev->graph, counts, offsets, n + 1, total);
fail:
    return st;
}

/* Slots for a round's voxel or edge table of n keys: 3× the previous round's distinct keys per
 * key times n (distinct keys grow at most linearly with the records, so the load stays near
 * 1/3 or below; a full table is retried larger by gb_cl_hash_unique, and a retry costs about
 * one pass, since each key stops probing within 64 probes once the table is full), else
 * first_guess, and never more than the 2n that holds every key at load ≤ 0.5. */
static uint32_t table_capacity(uint32_t last, uint32_t last_n, uint32_t n, uint64_t first_guess)
{
    uint64_t most = 2ull * n, want = last && last_n ? 3ull * last * n / last_n : first_guess, cap = 1024;
    if (want > most)
        want = most;
    while (cap < want && cap < (1ull << 31))
        cap <<= 1;
    return (uint32_t)cap;
}

/* Buffer i of the round (n records of elem bytes) filled with one field of the rows: the field
 * at byte offset field of gb_records, each row copied to its base. */
static gb_status upload_rows(gb_gbgi_device *dev, cl_mem *b, int i, const gb_records *rows, uint32_t num_rows,
                             const uint32_t *base, size_t field, size_t elem, uint32_t n)
{
    void *map = NULL;
    gb_status st = mk(dev, b, i, elem * n, NULL);
    if (st || (st = gb_cl_buffer_map_write(dev->ctx, b[i], elem * n, &map)))
        return st;
#pragma omp parallel for schedule(dynamic, 4)
    for (uint32_t y = 0; y < num_rows; y++) {
        const void *src;
        memcpy(&src, (const char *)&rows[y] + field, sizeof src);
        if (rows[y].count)
            memcpy((char *)map + elem * base[y], src, elem * rows[y].count);
    }
    return gb_cl_buffer_unmap(dev->ctx, b[i], map);
}

/* The first round's voxel table: voxels cover about voxel_px² pixels each on every surface
 * that paths reach, so 4 slots per pixel (at least 2^16) holds the scenes measured (the
 * Cornell box: 0.9 voxels per pixel at 128², 2 px; the suite's bleeding: 1.3 at 96²) at load
 * ≤ 1/3; more voxels cost one retry. */
static uint64_t first_voxel_guess(uint32_t num_samples, uint32_t spp)
{
    uint64_t px = spp ? num_samples / spp : num_samples;
    return px * 4u > 65536u ? px * 4u : 65536u;
}

static double tick(double *t)
{
    double now = gb_time_now(), d = now - *t;
    *t = now;
    return d;
}

/* Voxel keys of p.num_records points (buffers pos, noct, mat of b) into b[keys]; a point out of
 * the key's range sets b[B_STATUS]. With oct ≥ 0 also each point's octant and lit bit (from
 * b[ll]) into b[oct], for the refinement test. */
static gb_status launch_keys(gb_gbgi_device *dev, cl_mem *b, int pos, int noct, int mat, int keys, int ll, int oct,
                             gb_gbgi_params p)
{
    gb_status st = GB_OK;
    arg_list a = {dev->k[K_KEYS], 0, CL_SUCCESS};
    ARGS(&a, b[pos], b[noct], b[mat], b[keys]);
    arg(&a, sizeof p, &p);
    ARGS(&a, b[B_STATUS], ll >= 0 ? b[ll] : NULL, oct >= 0 ? b[oct] : NULL);
    GB_CL_TRY(a.err, st, done);
    st = launch(dev, dev->k[K_KEYS], p.num_records, "gb_gbgi_keys");
done:
    return st;
}

gb_status gb_gbgi_device_round(gb_gbgi_device *dev, const gb_records *rows, const gb_records *qrows,
                               uint32_t num_rows, const gb_samples *smp, gb_gbgi_params p, uint32_t max_slices,
                               double *sums, gb_gbgi_round_stats *rs)
{
    cl_mem b[B_COUNT];
    memset(b, 0, sizeof b);
    memset(rs, 0, sizeof *rs);
    gb_status st = GB_OK;
    uint32_t n = 0, nq = 0, ns = smp->count;
    uint32_t *base = NULL, *qbase = NULL;
    float *out = NULL, *part = NULL;
    gb_cl_hash *vh = &dev->vh, *eh = &dev->eh;
    double t = gb_time_now();
    arg_list a;

    /* Upload: each field's rows copied straight into the mapped device buffer, in parallel
     * (one copy; on PoCL the mapping is the buffer itself). eb and tb go as halves, scaled so
     * that the largest value is ~1024 (half keeps 11 bits of mantissa from 6e-5 to 65504 of the
     * scale; see tests for the precision). */
    base = gb_malloc_array((size_t)num_rows + 1u, sizeof(uint32_t));
    qbase = gb_malloc_array((size_t)num_rows + 1u, sizeof(uint32_t));
    out = gb_malloc_array((size_t)ns * 4 + 4, sizeof(float));
    if (!base || !qbase || !out) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for %u pixel samples", ns);
        goto done;
    }
    for (uint32_t y = 0; y < num_rows; y++) {
        base[y] = n;
        n += rows[y].count; /* below 2^32: gb_gbgi_pass1 checked */
    }
    base[num_rows] = n;
    for (uint32_t y = 0; y < num_rows; y++) {
        qbase[y] = nq;
        nq += qrows[y].count;
    }
    qbase[num_rows] = nq;
    float eb_max = 0.0f, tb_max = 0.0f;
#pragma omp parallel for schedule(dynamic, 4) reduction(max : eb_max, tb_max)
    for (uint32_t y = 0; y < num_rows; y++)
        for (size_t i = 0; i < (size_t)rows[y].count * 3; i++) {
            eb_max = fmaxf(eb_max, fabsf(rows[y].eb[i]));
            tb_max = fmaxf(tb_max, fabsf(rows[y].tb[i]));
        }
    p.eb_scale = eb_max > 0.0f && isfinite(eb_max) ? eb_max / 1024.0f : 1.0f;
    p.tb_scale = tb_max > 0.0f && isfinite(tb_max) ? tb_max / 1024.0f : 1.0f;
    p.num_records = n;
    p.num_samples = ns;
    p.num_materials = dev->num_materials;
    static const struct {
        int buf;
        size_t field, elem;
    } fields[] = {
        {B_POS, offsetof(gb_records, pos), 12},        {B_NOCT, offsetof(gb_records, n_oct), 4},
        {B_WOOCT, offsetof(gb_records, wo_oct), 4},    {B_MAT, offsetof(gb_records, mat), 4},
        {B_ALB, offsetof(gb_records, albedo), 4},      {B_WLOCT, offsetof(gb_records, wl_oct), 4},
        {B_LL, offsetof(gb_records, ll), 12},          {B_WBOCT, offsetof(gb_records, wb_oct), 4},
        {B_INVQB, offsetof(gb_records, inv_qb), 4},
    };
    for (size_t f = 0; f < sizeof fields / sizeof fields[0]; f++)
        if ((st = upload_rows(dev, b, fields[f].buf, rows, num_rows, base, fields[f].field, fields[f].elem, n)))
            goto done;
    /* Camera-only records (--aa): what their keys and the gather read. */
    for (size_t f = 0; f < 4 && nq; f++)
        if ((st = upload_rows(dev, b, B_QPOS + (int)f, qrows, num_rows, qbase, fields[f].field, fields[f].elem, nq)))
            goto done;
    {
        uint16_t *h = NULL;
        if ((st = mk(dev, b, B_EBTB, 12 * (size_t)n, NULL)) ||
            (st = gb_cl_buffer_map_write(dev->ctx, b[B_EBTB], 12 * (size_t)n, (void **)&h)))
            goto done;
#pragma omp parallel for schedule(dynamic, 4)
        for (uint32_t y = 0; y < num_rows; y++) {
            const gb_records *r = &rows[y];
            uint16_t *o = h + 6 * (size_t)base[y];
            for (size_t i = 0; i < r->count; i++)
                for (int c = 0; c < 3; c++) {
                    o[6 * i + c] = gb_half_from_float(r->eb[3 * i + c] / p.eb_scale);
                    o[6 * i + 3 + c] = gb_half_from_float(r->tb[3 * i + c] / p.tb_scale);
                }
        }
        if ((st = gb_cl_buffer_unmap(dev->ctx, b[B_EBTB], h)))
            goto done;
    }
    if ((st = mk(dev, b, B_FIRST, 4 * (size_t)ns, smp->first)) || (st = mk(dev, b, B_CHAIN, 12 * (size_t)ns, smp->chain)) ||
        (st = mk(dev, b, B_SBSDF, sizeof(gb_bsdf) * (size_t)ns, smp->bsdf)))
        goto done;
    uint32_t zero = 0;
    if ((st = mk(dev, b, B_STATUS, 4, &zero)))
        goto done;
    rs->stage[GB_STAGE_UPLOAD] += tick(&t);

    /* Voxels: keys, dense ids (in order of fmix64, gb_cl_hash_compact), CSR of records by voxel. */
    if ((st = mk(dev, b, B_KEYS, 8 * (size_t)n, NULL)) || (st = mk(dev, b, B_RECVOX, 4 * (size_t)n, NULL)) ||
        (st = mk(dev, b, B_VKEYS, 8 * (size_t)n, NULL)))
        goto done;
    /* Each record's octant and lit bit: the refinement test's counts, the irradiance vectors'
     * lit test (gb_gbgi_lit_agree). */
    if ((st = mk(dev, b, B_ROCT, (size_t)n, NULL)))
        goto done;
    if ((st = launch_keys(dev, b, B_POS, B_NOCT, B_MAT, B_KEYS, B_LL, B_ROCT, p)))
        goto done;
    uint32_t kst = 0;
    if ((st = gb_cl_buffer_read(dev->ctx, b[B_STATUS], 4, &kst)))
        goto done;
    if (kst == GB_KERR_KEY_RANGE) {
        st = gb_errorf(GB_RANGE, "gbgi: a hit point is outside the voxel-key range (DESIGN §4: 2^14 cells per axis "
                                 "and level, 1024 materials)");
        goto done;
    }
    uint32_t nv = 0;
    uint32_t vcap = table_capacity(dev->last_voxels, dev->last_records, n, first_voxel_guess(ns, p.spp));
    if ((st = gb_cl_hash_unique(dev->graph, b[B_KEYS], n, vcap, vh, b[B_RECVOX], b[B_VKEYS], &nv)))
        goto done;
    p.num_voxels = nv;
    /* Refinement (gb_gbgi_refine_test): voxels whose octants disagree about the light get the
     * keys of finer voxels for their records, and the voxels are numbered again. */
    if (p.refine && nv) {
        uint32_t zeros[2] = {0, 0}, rstat[2] = {0, 0};
        size_t cnt_bytes = 16 * sizeof(uint64_t) * (size_t)nv; /* gb_gbgi_refine_count */
        if ((st = mk(dev, b, B_RCNT, cnt_bytes, NULL)) || (st = mk(dev, b, B_RSPLIT, (size_t)nv, NULL)) ||
            (st = mk(dev, b, B_RSTAT, 8, zeros)) || (st = gb_cl_buffer_fill(dev->ctx, b[B_RCNT], &zero, 4, cnt_bytes)))
            goto done;
        a = (arg_list){dev->k[K_REFINE_COUNT], 0, CL_SUCCESS};
        ARGS(&a, b[B_RECVOX], b[B_ROCT], b[B_RCNT]);
        arg(&a, sizeof p, &p);
        GB_CL_TRY(a.err, st, done);
        if ((st = launch(dev, dev->k[K_REFINE_COUNT], n, "gb_gbgi_refine_count")))
            goto done;
        a = (arg_list){dev->k[K_REFINE_FLAGS], 0, CL_SUCCESS};
        ARGS(&a, b[B_RCNT], b[B_RSPLIT], b[B_RSTAT]);
        arg(&a, sizeof p, &p);
        GB_CL_TRY(a.err, st, done);
        if ((st = launch(dev, dev->k[K_REFINE_FLAGS], nv, "gb_gbgi_refine_flags")) ||
            (st = gb_cl_buffer_read(dev->ctx, b[B_RSTAT], 8, rstat)))
            goto done;
        if (rstat[0]) {
            a = (arg_list){dev->k[K_REFINE_KEYS], 0, CL_SUCCESS};
            ARGS(&a, b[B_POS], b[B_NOCT], b[B_MAT], b[B_RECVOX], b[B_RSPLIT], b[B_KEYS], b[B_RSTAT]);
            arg(&a, sizeof p, &p);
            GB_CL_TRY(a.err, st, done);
            if ((st = launch(dev, dev->k[K_REFINE_KEYS], n, "gb_gbgi_refine_keys")) ||
                (st = gb_cl_buffer_read(dev->ctx, b[B_RSTAT], 8, rstat)))
                goto done;
        }
        if (rstat[1]) {
            uint64_t want = 2ull * ((uint64_t)nv + rstat[1]);
            uint32_t cap2 = vh->capacity;
            while (cap2 < want && cap2 < (1u << 31))
                cap2 <<= 1;
            if ((st = gb_cl_hash_unique(dev->graph, b[B_KEYS], n, cap2, vh, b[B_RECVOX], b[B_VKEYS], &nv)))
                goto done;
            p.num_voxels = nv;
        }
    }
    /* Camera-only samples: their keys, looked up in the voxel table (GB_ID_NONE: no record). */
    if ((st = mk(dev, b, B_QVOX, 4 * (size_t)nq, NULL)))
        goto done;
    if (nq) {
        gb_gbgi_params pq = p;
        pq.num_records = nq;
        if ((st = mk(dev, b, B_QKEYS, 8 * (size_t)nq, NULL)))
            goto done;
        if ((st = launch_keys(dev, b, B_QPOS, B_QNOCT, B_QMAT, B_QKEYS, -1, -1, pq)) ||
            (st = gb_cl_hash_lookup(dev->graph, vh, b[B_QKEYS], nq, b[B_QVOX])))
            goto done;
    }
    if ((st = mk(dev, b, B_VOXOFF, 4 * ((size_t)nv + 1), NULL)) || (st = mk(dev, b, B_VOXRECS, 4 * (size_t)n, NULL)))
        goto done;
    if ((st = gb_cl_csr_build(dev->graph, b[B_RECVOX], n, nv, b[B_VOXOFF], b[B_VOXRECS], NULL)))
        goto done;
    if ((st = mk(dev, b, B_VOXN, 12 * (size_t)nv, NULL)) || (st = mk(dev, b, B_VOXO, 4 * (size_t)nv, NULL)) ||
        (st = mk(dev, b, B_VOXALB, 12 * (size_t)nv, NULL)) || (st = mk(dev, b, B_VOXK, 4 * (size_t)nv, NULL)) ||
        (st = mk(dev, b, B_VOXNB, 4 * ((size_t)nv + 1), NULL)) ||
        (st = mk(dev, b, B_NODEOFF, 4 * ((size_t)nv + 1), NULL)))
        goto done;
    a = (arg_list){dev->k[K_INFO], 0, CL_SUCCESS};
    ARGS(&a, b[B_VOXOFF], b[B_VOXRECS], b[B_NOCT], b[B_ALB], b[B_POS], b[B_VKEYS], dev->materials, b[B_VOXN], b[B_VOXO],
         b[B_VOXALB], b[B_VOXK], b[B_VOXNB]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_INFO], nv, "gb_gbgi_voxel_info")))
        goto done;
    uint32_t nn = 0;
    if ((st = offsets_from_counts(dev, b[B_VOXNB], nv, b[B_NODEOFF], &nn)))
        goto done;
    p.num_nodes = nn;
    rs->stage[GB_STAGE_VOXELS] += tick(&t);

    /* Edges: continuation targets, (voxel, node) keys, dense edge ids, CSR by source. */
    if ((st = mk(dev, b, B_RECNODE, 4 * (size_t)n, NULL)) || (st = mk(dev, b, B_EKEYS, 8 * (size_t)n, NULL)) ||
        (st = mk(dev, b, B_RECEDGE, 4 * (size_t)n, NULL)) || (st = mk(dev, b, B_DEKEYS, 8 * (size_t)n, NULL)))
        goto done;
    a = (arg_list){dev->k[K_REC_NODE], 0, CL_SUCCESS};
    ARGS(&a, b[B_MAT], b[B_WBOCT], b[B_RECVOX], b[B_VOXN], b[B_VOXK], b[B_NODEOFF], b[B_RECNODE]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_REC_NODE], n, "gb_gbgi_rec_node")))
        goto done;
    if ((st = gb_cl_edge_keys(dev->graph, b[B_RECVOX], b[B_RECNODE], n, b[B_EKEYS])))
        goto done;
    uint32_t ne = 0;
    uint32_t ecap = table_capacity(dev->last_edges, dev->last_records, n, 2ull * n);
    if ((st = gb_cl_hash_unique(dev->graph, b[B_EKEYS], n, ecap, eh, b[B_RECEDGE], b[B_DEKEYS], &ne)))
        goto done;
    p.num_edges = ne;
    /* Record fields in voxel order (CSR permutation), so that the weights and the gather read
     * each voxel's records as one contiguous range. */
    if ((st = mk(dev, b, B_PWL, 4 * (size_t)n, NULL)) || (st = mk(dev, b, B_PLL, 12 * (size_t)n, NULL)) ||
        (st = mk(dev, b, B_PWB, 4 * (size_t)n, NULL)) || (st = mk(dev, b, B_PIQB, 4 * (size_t)n, NULL)) ||
        (st = mk(dev, b, B_PEBTB, 12 * (size_t)n, NULL)) || (st = mk(dev, b, B_PNODE, 4 * (size_t)n, NULL)) ||
        (st = mk(dev, b, B_PEDGE, 4 * (size_t)n, NULL)) || (st = mk(dev, b, B_PN, 4 * (size_t)n, NULL)))
        goto done;
    a = (arg_list){dev->k[K_PERMUTE], 0, CL_SUCCESS};
    ARGS(&a, b[B_VOXRECS], b[B_WLOCT], b[B_LL], b[B_WBOCT], b[B_INVQB], b[B_EBTB], b[B_RECNODE], b[B_RECEDGE],
         b[B_NOCT], b[B_PWL], b[B_PLL], b[B_PWB], b[B_PIQB], b[B_PEBTB], b[B_PNODE], b[B_PEDGE], b[B_PN]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_PERMUTE], n, "gb_gbgi_permute")) || (st = finish(dev)))
        goto done;
    rs->stage[GB_STAGE_EDGES] += tick(&t);
    {
        /* Edge sources from the dense keys, read back and rewritten: small next to the
         * records, and it keeps graph.cl's CSR build the only one. */
        uint64_t *dk = gb_malloc_array(ne ? ne : 1, sizeof(uint64_t));
        uint32_t *src = gb_malloc_array(ne ? ne : 1, sizeof(uint32_t));
        if (!dk || !src) {
            gb_free(dk);
            gb_free(src);
            st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for %u edges", ne);
            goto done;
        }
        st = ne ? gb_cl_buffer_read(dev->ctx, b[B_DEKEYS], 8 * (size_t)ne, dk) : GB_OK;
        for (uint32_t e = 0; e < ne; e++)
            src[e] = gb_edge_key_src(dk[e]);
        if (!st)
            st = mk(dev, b, B_ESRC, 4 * (size_t)ne, src);
        gb_free(dk);
        gb_free(src);
        if (st)
            goto done;
    }
    if ((st = mk(dev, b, B_EOFF, 4 * ((size_t)nv + 1), NULL)) || (st = mk(dev, b, B_ELIST, 4 * (size_t)ne, NULL)) ||
        (st = mk(dev, b, B_POSDST, 4 * (size_t)ne, NULL)) || (st = mk(dev, b, B_POSWN, 4 * ((size_t)ne + 1), NULL)) ||
        (st = mk(dev, b, B_EDGEPOS, 4 * (size_t)ne, NULL)) || (st = mk(dev, b, B_WOFF, 4 * ((size_t)ne + 1), NULL)))
        goto done;
    if ((st = gb_cl_csr_build(dev->graph, b[B_ESRC], ne, nv, b[B_EOFF], b[B_ELIST], NULL)))
        goto done;
    a = (arg_list){dev->k[K_EDGE_LAYOUT], 0, CL_SUCCESS};
    ARGS(&a, b[B_DEKEYS], b[B_ELIST], b[B_VOXNB], b[B_POSDST], b[B_POSWN], b[B_EDGEPOS]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_EDGE_LAYOUT], ne, "gb_gbgi_edge_layout")))
        goto done;
    uint32_t nw = 0;
    if ((st = offsets_from_counts(dev, b[B_POSWN], ne, b[B_WOFF], &nw)))
        goto done;
    rs->stage[GB_STAGE_CSR] += tick(&t);

    /* Weights D and W (DESIGN §5). */
    if ((st = mk(dev, b, B_NODEVOX, 4 * (size_t)nn, NULL)) || (st = mk(dev, b, B_W, 16 * (size_t)nw, NULL)) ||
        (st = mk(dev, b, B_D, 16 * (size_t)nn, NULL)) || (st = mk(dev, b, B_L, 16 * (size_t)nn, NULL)) ||
        (st = mk(dev, b, B_Y, 16 * (size_t)nn, NULL)))
        goto done;
    if (nw && (st = gb_cl_buffer_fill(dev->ctx, b[B_W], &zero, 4, 16 * (size_t)nw)))
        goto done;
    a = (arg_list){dev->k[K_NODE_VOXEL], 0, CL_SUCCESS};
    ARGS(&a, b[B_NODEOFF], b[B_NODEVOX]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_NODE_VOXEL], nv, "gb_gbgi_node_voxel")))
        goto done;
    a = (arg_list){dev->k[K_WEIGHTS], 0, CL_SUCCESS};
    ARGS(&a, b[B_NODEVOX], b[B_NODEOFF], b[B_VOXOFF], b[B_VOXN], b[B_VOXALB], b[B_VOXK], b[B_VKEYS], dev->materials,
         b[B_PWL], b[B_PLL], b[B_PWB], b[B_PIQB], b[B_PEBTB], b[B_PEDGE], b[B_EDGEPOS], b[B_WOFF], b[B_PN],
         b[B_W], b[B_D]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_WEIGHTS], nn, "gb_gbgi_weights")))
        goto done;
    a = (arg_list){dev->k[K_ROW_CLAMP], 0, CL_SUCCESS};
    ARGS(&a, b[B_NODEVOX], b[B_NODEOFF], b[B_EOFF], b[B_WOFF], b[B_W]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_ROW_CLAMP], nn, "gb_gbgi_row_clamp")) || (st = finish(dev)))
        goto done;
    rs->stage[GB_STAGE_CSR] += tick(&t);

    /* Depth-sliced transfer: L = D, x = D; then y = A·x, L += y, x <-> y. */
    uint32_t groups = (nn + dev->local - 1) / dev->local;
    part = gb_malloc_array(groups ? groups : 1, sizeof(float));
    if (!part) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory");
        goto done;
    }
    if ((st = mk(dev, b, B_X, 16 * (size_t)nn, NULL)) || (st = mk(dev, b, B_PART, 4 * (size_t)(groups ? groups : 1), NULL)))
        goto done;
    if (nn) {
        GB_CL_TRY(clEnqueueCopyBuffer(dev->ctx->queue, b[B_D], b[B_L], 0, 0, 16 * (size_t)nn, 0, NULL, NULL), st, done);
        GB_CL_TRY(clEnqueueCopyBuffer(dev->ctx->queue, b[B_D], b[B_X], 0, 0, 16 * (size_t)nn, 0, NULL, NULL), st, done);
    }
    double total = 0.0;
    rs->slices = max_slices >= 1 ? 1 : 0;
    if (nn && max_slices >= 2) {
        float *dd = gb_malloc_array((size_t)nn * 4, sizeof(float));
        if (!dd) {
            st = gb_errorf(GB_NOMEM, "gbgi: out of host memory");
            goto done;
        }
        st = gb_cl_buffer_read(dev->ctx, b[B_D], 16 * (size_t)nn, dd);
        for (size_t i = 0; i < (size_t)nn; i++)
            total += (double)dd[4 * i] + dd[4 * i + 1] + dd[4 * i + 2];
        gb_free(dd);
        if (st)
            goto done;
    }
    for (uint32_t s = 2; s <= max_slices && nn; s++) {
        a = (arg_list){dev->k[K_TRANSFER], 0, CL_SUCCESS};
        ARGS(&a, b[B_NODEVOX], b[B_NODEOFF], b[B_EOFF], b[B_POSDST], b[B_WOFF], b[B_W], b[B_X], b[B_Y], b[B_L],
             b[B_PART]);
        arg(&a, sizeof(float) * dev->local, NULL);
        arg(&a, sizeof p, &p);
        GB_CL_TRY(a.err, st, done);
        if ((st = launch(dev, dev->k[K_TRANSFER], nn, "gb_gbgi_transfer")))
            goto done;
        if ((st = gb_cl_buffer_read(dev->ctx, b[B_PART], 4 * (size_t)groups, part)))
            goto done;
        double slice = 0.0;
        for (uint32_t g = 0; g < groups; g++)
            slice += part[g];
        total += slice;
        rs->slices = s;
        cl_mem tmp = b[B_X];
        b[B_X] = b[B_Y];
        b[B_Y] = tmp;
        /* Early stop as in the host reference: a slice below 1e-6 of the sum. */
        if (!(slice > 1e-6 * total))
            break;
    }
    rs->stage[GB_STAGE_TRANSFER] += tick(&t);

    /* Light-sample coverage (gbgi/cover.h), then the irradiance vectors of the linear gather. */
    a = (arg_list){dev->k[K_COVER], 0, CL_SUCCESS};
    ARGS(&a, b[B_VOXOFF], b[B_VOXRECS], b[B_NOCT], b[B_PN], b[B_PWL], b[B_PLL]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_COVER], nv, "gb_gbgi_cover")))
        goto done;
    if ((st = mk(dev, b, B_G, 48 * (size_t)nv, NULL)) || (st = mk(dev, b, B_GI, 48 * (size_t)nv, NULL)) ||
        (st = mk(dev, b, B_GS, 48 * (size_t)nv, NULL)) || (st = mk(dev, b, B_GC, 16 * (size_t)nv, NULL)) ||
        (st = mk(dev, b, B_GE, 48 * (size_t)nv, NULL)))
        goto done;
    a = (arg_list){dev->k[K_IRRADIANCE], 0, CL_SUCCESS};
    ARGS(&a, b[B_VOXOFF], b[B_PWL], b[B_PLL], b[B_PWB], b[B_PIQB], b[B_PEBTB], b[B_PNODE], b[B_L], b[B_VOXN],
         b[B_VOXALB], b[B_VKEYS], dev->materials, b[B_VOXRECS], b[B_ROCT], b[B_PN], b[B_G], b[B_GI], b[B_GC], b[B_GE]);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_IRRADIANCE], nv, "gb_gbgi_irradiance")))
        goto done;
    uint32_t vmask = vh->capacity - 1u;
    a = (arg_list){dev->k[K_SMOOTH], 0, CL_SUCCESS};
    ARGS(&a, b[B_GI], b[B_GC], b[B_GE], b[B_VKEYS], vh->table, vh->slot_ids, b[B_VOXN], b[B_VOXO], b[B_GS]);
    arg(&a, sizeof vmask, &vmask);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_SMOOTH], nv, "gb_gbgi_smooth")))
        goto done;
    /* Primary gather (DESIGN §6), in sample order. */
    if ((st = mk(dev, b, B_OUT, 16 * (size_t)ns, NULL)))
        goto done;
    if (ns && (st = gb_cl_buffer_fill(dev->ctx, b[B_OUT], &zero, 4, 16 * (size_t)ns)))
        goto done;
    a = (arg_list){dev->k[K_GATHER], 0, CL_SUCCESS};
    ARGS(&a, b[B_FIRST], b[B_CHAIN], b[B_SBSDF], b[B_RECVOX], b[B_VOXOFF], b[B_NOCT], b[B_WOOCT],
         b[B_QVOX], nq ? b[B_QNOCT] : b[B_NOCT], nq ? b[B_QWOOCT] : b[B_WOOCT], b[B_PWL], b[B_PLL], b[B_PWB], b[B_PIQB], b[B_PEBTB], b[B_PNODE], b[B_L], b[B_G], b[B_GS], b[B_GI], b[B_VOXN],
         b[B_POS], b[B_MAT], nq ? b[B_QPOS] : b[B_POS], nq ? b[B_QMAT] : b[B_MAT], b[B_VKEYS], vh->table, vh->slot_ids, b[B_OUT]);
    arg(&a, sizeof vmask, &vmask);
    arg(&a, sizeof p, &p);
    GB_CL_TRY(a.err, st, done);
    if ((st = launch(dev, dev->k[K_GATHER], ns, "gb_gbgi_gather")))
        goto done;
    if ((st = gb_cl_buffer_read(dev->ctx, b[B_OUT], 16 * (size_t)ns, out)))
        goto done;
    rs->stage[GB_STAGE_GATHER] += tick(&t);
    for (uint32_t j = 0; j < ns; j++) {
        const float *c = &out[4 * (size_t)j];
        if (c[3] != 0.0f && p.aa > 1u)
            /* A camera-only sample whose voxel holds no record: its path sample's colour (the
             * first of its group of aa; out[j0].w is 0, as a path sample's voxel always exists). */
            c = &out[4 * ((size_t)j - j % p.aa)];
        if (!(isfinite(c[0]) && isfinite(c[1]) && isfinite(c[2]))) {
            rs->nonfinite++; /* dropped, counted in the stats' nonfinite_samples */
            continue;
        }
        size_t px = j / p.spp;
        sums[3 * px] += c[0];
        sums[3 * px + 1] += c[1];
        sums[3 * px + 2] += c[2];
    }
    rs->voxels = nv;
    rs->nodes = nn;
    rs->edges = ne;
    dev->last_voxels = nv;
    dev->last_edges = ne;
    dev->last_records = n;
    rs->stage[GB_STAGE_FILM] += tick(&t);
done:
    if (st != GB_OK) {
        gb_cl_hash_cleanup(dev->graph, vh);
        gb_cl_hash_cleanup(dev->graph, eh);
        gb_cl_graph_release_scratch(dev->graph);
    }
    /* Keep the buffers for the next round; after a failure give everything back, so that a
     * halved round starts from free memory (DESIGN §7). */
    for (int i = 0; i < B_COUNT; i++) {
        if (st == GB_OK && b[i]) {
            dev->pool[i] = b[i];
            dev->pool_size[i] = dev->size[i];
            b[i] = NULL;
        } else {
            gb_cl_buffer_release(dev->ctx, &b[i]);
            gb_cl_buffer_release(dev->ctx, &dev->pool[i]);
        }
    }
    gb_free(base);
    gb_free(qbase);
    gb_free(out);
    gb_free(part);
    return st;
}
