/* SPDX-License-Identifier: MIT */
#include "cl/graph_kernels.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cl/buffer.h"
#include "cl/check.h"
#include "cl/launch.h"
#include "cl/program.h"
#include "common/hash.h"
#include "common/layout.h"
#include "common/pack.h"
#include "core/alloc.h"
#include "core/log.h"

/* One program holds every graph kernel (kernels/graph/graph.cl includes the parts). */
enum { P_GRAPH, P_COUNT };
enum { P_HASH = P_GRAPH, P_SCAN = P_GRAPH, P_CSR = P_GRAPH, P_SEGSUM = P_GRAPH, P_TRANSFER = P_GRAPH };
static const char *const program_names[P_COUNT] = {"graph/graph.cl"};

enum {
    K_HASH_CLEAR, K_HASH_INSERT, K_EDGE_KEYS, K_HASH_COUNT, K_HASH_WRAP, K_HASH_ASSIGN, K_HASH_IDS, K_HASH_LOOKUP,
    K_HASH_FLAG, K_HASH_ASSIGN_SLOTS,
    K_SCAN_REDUCE, K_SCAN_TILE, K_CSR_PARTITION, K_CSR_BUCKET, K_CSR_PERMUTE, K_SEGSUM,
    K_TRANSFER, K_COUNT
};
static const struct {
    int program;
    const char *name;
} kernel_defs[K_COUNT] = {
    {P_HASH, "gb_hash_clear"},   {P_HASH, "gb_hash_insert"},   {P_HASH, "gb_edge_keys"},
    {P_HASH, "gb_hash_count"},   {P_HASH, "gb_hash_wrap"},     {P_HASH, "gb_hash_assign"},
    {P_HASH, "gb_hash_ids"},
    {P_HASH, "gb_hash_lookup"},  {P_HASH, "gb_hash_flag"},     {P_HASH, "gb_hash_assign_slots"},
    {P_SCAN, "gb_scan_reduce"},  {P_SCAN, "gb_scan_tile"},
    {P_CSR, "gb_csr_partition"}, {P_CSR, "gb_csr_bucket"},
    {P_CSR, "gb_csr_permute"},   {P_SEGSUM, "gb_segmented_sum"}, {P_TRANSFER, "gb_transfer_sweep"},
};

enum { S_REC_SLOT, S_CSR_WORDS, S_CSR_STARTS, S_COUNT };

struct gb_cl_graph {
    gb_cl_context *ctx;
    size_t local;
    cl_program programs[P_COUNT];
    cl_kernel kernels[K_COUNT];
    cl_mem status; /* one uint: the kernels' error word */
    cl_mem zero;   /* one uint 0: the tile offsets of a single-tile scan */
    cl_mem total;  /* one uint: a scan's total */
    cl_mem spill;  /* one uint: the hash compaction's wrap correction (gb_hash_wrap) */
    int per_slot;  /* the compaction: 1 per slot (GPUs), 0 in chunks (gb_cl_graph_set_compaction) */
    /* Temporaries kept between calls (fresh buffers cost page faults on PoCL, where device
     * memory is host memory); gb_cl_graph_release_scratch() gives them back. */
    cl_mem scratch[S_COUNT];
    size_t scratch_size[S_COUNT];
    double build_seconds;
    int cached;
};

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#define ARG(k, i, v) GB_CL_TRY(clSetKernelArg((k), (i), sizeof(v), &(v)), st, fail)

static gb_graph_params params(uint32_t n, uint32_t mask, uint32_t segs, uint32_t channels)
{
    gb_graph_params p;
    p.n = n;
    p.mask = mask;
    p.num_segments = segs;
    p.num_channels = channels;
    return p;
}

static gb_status launch(gb_cl_graph *g, cl_kernel k, size_t n) { return gb_cl_launch(g->ctx, k, n, g->local); }

static gb_status reset_status(gb_cl_graph *g)
{
    uint32_t zero = 0;
    return gb_cl_buffer_write(g->ctx, g->status, sizeof zero, &zero);
}

static gb_status read_status(gb_cl_graph *g, uint32_t *code)
{
    return gb_cl_buffer_read(g->ctx, g->status, sizeof *code, code);
}

static gb_status graph_create(gb_cl_context *ctx, size_t local_size, const char *options, cl_program program,
                              gb_cl_graph **out)
{
    gb_status st = GB_OK;
    *out = NULL;
    if (local_size == 0)
        local_size = 64;
    if ((local_size & (local_size - 1)) != 0 || local_size > 256 || local_size > ctx->info.max_work_group_size)
        return gb_errorf(GB_USAGE, "graph kernels: local size %zu is not a power of two in 1..256 (device max %zu)",
                         local_size, ctx->info.max_work_group_size);
    gb_cl_graph *g = gb_calloc(1, sizeof *g);
    if (!g)
        return gb_errorf(GB_NOMEM, "out of host memory creating the graph kernels");
    g->ctx = ctx;
    g->local = local_size;
    gb_cl_graph_set_compaction(g, GB_CL_COMPACT_AUTO);
    double t0 = now_s();
    for (int i = 0; i < P_COUNT; i++) {
        int hit = 0;
        if (program) {
            GB_CL_TRY(clRetainProgram(program), st, fail);
            g->programs[i] = program;
            continue;
        }
        if ((st = gb_cl_program_build(ctx, program_names[i], options, &hit, &g->programs[i])) != GB_OK)
            goto fail;
        g->cached += hit;
    }
    g->build_seconds = now_s() - t0;
    for (int i = 0; i < K_COUNT; i++)
        if ((st = gb_cl_kernel_create(g->programs[kernel_defs[i].program], kernel_defs[i].name, &g->kernels[i])) != GB_OK)
            goto fail;
    uint32_t zero = 0;
    if ((st = gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, sizeof zero, NULL, &g->status)) != GB_OK ||
        (st = gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof zero, &zero, &g->zero)) != GB_OK ||
        (st = gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, sizeof zero, NULL, &g->total)) != GB_OK ||
        (st = gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, sizeof zero, NULL, &g->spill)) != GB_OK)
        goto fail;
    *out = g;
    return GB_OK;
fail:
    gb_cl_graph_destroy(g);
    return st;
}

gb_status gb_cl_graph_create(gb_cl_context *ctx, size_t local_size, const char *options, gb_cl_graph **out)
{
    return graph_create(ctx, local_size, options, NULL, out);
}

gb_status gb_cl_graph_create_in(gb_cl_context *ctx, size_t local_size, cl_program program, gb_cl_graph **out)
{
    return graph_create(ctx, local_size, NULL, program, out);
}

/* Buffer i of the scratch pool with room for at least bytes (grown, never shrunk). */
static gb_status scratch(gb_cl_graph *g, int i, size_t bytes, cl_mem *out)
{
    bytes = bytes ? bytes : 4;
    if (!g->scratch[i] || g->scratch_size[i] < bytes) {
        gb_cl_buffer_release(g->ctx, &g->scratch[i]);
        g->scratch_size[i] = 0;
        gb_status st = gb_cl_buffer_create(g->ctx, CL_MEM_READ_WRITE, bytes, NULL, &g->scratch[i]);
        if (st != GB_OK)
            return st;
        g->scratch_size[i] = bytes;
    }
    *out = g->scratch[i];
    return GB_OK;
}

void gb_cl_graph_release_scratch(gb_cl_graph *g)
{
    if (!g)
        return;
    clFinish(g->ctx->queue);
    for (int i = 0; i < S_COUNT; i++) {
        gb_cl_buffer_release(g->ctx, &g->scratch[i]);
        g->scratch_size[i] = 0;
    }
}

void gb_cl_graph_destroy(gb_cl_graph *g)
{
    if (!g)
        return;
    gb_cl_graph_release_scratch(g);
    gb_cl_buffer_release(g->ctx, &g->spill);
    gb_cl_buffer_release(g->ctx, &g->total);
    gb_cl_buffer_release(g->ctx, &g->zero);
    gb_cl_buffer_release(g->ctx, &g->status);
    for (int i = K_COUNT - 1; i >= 0; i--)
        if (g->kernels[i])
            clReleaseKernel(g->kernels[i]);
    for (int i = P_COUNT - 1; i >= 0; i--)
        if (g->programs[i])
            clReleaseProgram(g->programs[i]);
    gb_free(g);
}

void gb_cl_graph_set_compaction(gb_cl_graph *g, int mode)
{
    const char *e = getenv("GBGI_HASH_COMPACT");
    if (mode == GB_CL_COMPACT_AUTO && e && strcmp(e, "slots") == 0)
        mode = GB_CL_COMPACT_SLOTS;
    else if (mode == GB_CL_COMPACT_AUTO && e && strcmp(e, "chunks") == 0)
        mode = GB_CL_COMPACT_CHUNKS;
    else if (mode == GB_CL_COMPACT_AUTO && e && *e)
        gb_warnf("GBGI_HASH_COMPACT=%s is neither chunks nor slots: ignored", e);
    if (mode == GB_CL_COMPACT_AUTO)
        mode = (g->ctx->info.type & (CL_DEVICE_TYPE_GPU | CL_DEVICE_TYPE_ACCELERATOR)) ? GB_CL_COMPACT_SLOTS
                                                                                      : GB_CL_COMPACT_CHUNKS;
    g->per_slot = mode == GB_CL_COMPACT_SLOTS;
}

int gb_cl_graph_compaction(const gb_cl_graph *g) { return g->per_slot ? GB_CL_COMPACT_SLOTS : GB_CL_COMPACT_CHUNKS; }

double gb_cl_graph_build_seconds(const gb_cl_graph *g) { return g->build_seconds; }
int gb_cl_graph_cached_programs(const gb_cl_graph *g) { return g->cached; }

gb_status gb_cl_hash_init(gb_cl_graph *g, uint32_t capacity, gb_cl_hash *h)
{
    gb_status st = GB_OK;
    if (capacity == 0 || (capacity & (capacity - 1u)) != 0 || capacity > (1u << 31)) {
        gb_cl_hash_cleanup(g, h);
        return gb_errorf(GB_USAGE, "hash table capacity %u is not a power of two in 1..2^31", capacity);
    }
    if (!h->table || h->allocated < capacity || (g->per_slot && !h->rank_slots)) {
        gb_cl_hash_cleanup(g, h);
        if ((st = gb_cl_buffer_create(g->ctx, CL_MEM_READ_WRITE, (size_t)capacity * 8u, NULL, &h->table)) != GB_OK ||
            (st = gb_cl_buffer_create(g->ctx, CL_MEM_READ_WRITE,
                                      (size_t)(g->per_slot ? capacity : gb_hash_chunks(capacity)) * 4u, NULL,
                                      &h->rank)) != GB_OK ||
            (st = gb_cl_buffer_create(g->ctx, CL_MEM_READ_WRITE, ((size_t)capacity + 63u) / 64u * 8u, NULL,
                                      &h->occ)) != GB_OK ||
            (st = gb_cl_buffer_create(g->ctx, CL_MEM_READ_WRITE, (size_t)capacity * 4u, NULL, &h->slot_ids)) != GB_OK) {
            gb_cl_hash_cleanup(g, h);
            return st;
        }
        h->allocated = capacity;
        h->rank_slots = g->per_slot;
    }
    h->capacity = capacity;
    if ((st = gb_cl_hash_clear(g, h)) != GB_OK)
        gb_cl_hash_cleanup(g, h);
    return st;
}

void gb_cl_hash_cleanup(gb_cl_graph *g, gb_cl_hash *h)
{
    gb_cl_buffer_release(g->ctx, &h->slot_ids);
    gb_cl_buffer_release(g->ctx, &h->occ);
    gb_cl_buffer_release(g->ctx, &h->rank);
    gb_cl_buffer_release(g->ctx, &h->table);
    h->capacity = 0;
    h->allocated = 0;
}

gb_status gb_cl_hash_clear(gb_cl_graph *g, gb_cl_hash *h)
{
    gb_status st = GB_OK;
    cl_kernel k = g->kernels[K_HASH_CLEAR];
    gb_graph_params p = params(h->capacity, h->capacity - 1u, 0, 0);
    ARG(k, 0, h->table);
    ARG(k, 1, p);
    st = launch(g, k, h->capacity);
fail:
    return st;
}

gb_status gb_cl_hash_insert(gb_cl_graph *g, gb_cl_hash *h, cl_mem keys, uint32_t n, cl_mem rec_slot)
{
    gb_status st = GB_OK;
    uint32_t code = 0;
    cl_kernel k = g->kernels[K_HASH_INSERT];
    gb_graph_params p = params(n, h->capacity - 1u, 0, 0);
    if (n == 0)
        return GB_OK;
    if ((st = reset_status(g)) != GB_OK)
        return st;
    ARG(k, 0, keys);
    ARG(k, 1, h->table);
    ARG(k, 2, rec_slot);
    ARG(k, 3, p);
    ARG(k, 4, g->status);
    if ((st = launch(g, k, n)) != GB_OK || (st = read_status(g, &code)) != GB_OK)
        goto fail;
    if (code == GB_KERR_TABLE_FULL) {
        gb_debugf("hash insert: table of %u slots is full for %u keys", h->capacity, n);
        st = GB_TABLE_FULL;
    } else if (code != GB_KERR_OK) {
        st = gb_errorf(GB_OPENCL, "hash insert: unexpected kernel status %u", code);
    }
fail:
    return st;
}

gb_status gb_cl_hash_compact(gb_cl_graph *g, gb_cl_hash *h, cl_mem rec_slot, uint32_t n, cl_mem ids,
                             cl_mem dense_keys, uint32_t *count)
{
    gb_status st = GB_OK;
    uint32_t total = 0;
    gb_graph_params p = params(h->capacity, h->capacity - 1u, 0, 0);
    *count = 0;
    if (n == 0)
        return GB_OK;
    /* The chunks' occupied slots (or, per slot, the occupancy flags), ranked in place by the scan
     * (h->rank serves as both). The chunk kernels are a serial loop per work-item: work-groups
     * of one, like the CSR's. */
    uint32_t chunks = gb_hash_chunks(h->capacity);
    if (g->per_slot && !h->rank_slots)
        return gb_errorf(GB_USAGE, "hash compact: the table was made for the compaction in chunks");
    cl_kernel k = g->kernels[g->per_slot ? K_HASH_FLAG : K_HASH_COUNT];
    ARG(k, 0, h->table);
    ARG(k, 1, h->rank);
    if (g->per_slot) {
        ARG(k, 2, p);
    } else {
        ARG(k, 2, h->occ);
        ARG(k, 3, p);
    }
    if ((st = g->per_slot ? launch(g, k, h->capacity) : gb_cl_launch(g->ctx, k, chunks, 1)) != GB_OK ||
        (st = gb_cl_scan(g, h->rank, h->rank, g->per_slot ? h->capacity : chunks, &total)) != GB_OK)
        goto fail;
    /* No empty slot: no cluster has a first slot, and the insert may have been lucky to fit the
     * last key; the same status as a key that found no room, so the caller retries larger. */
    if (total == h->capacity) {
        gb_debugf("hash compact: table of %u slots has no empty slot", h->capacity);
        return GB_TABLE_FULL;
    }
    k = g->kernels[K_HASH_WRAP];
    ARG(k, 0, h->table);
    ARG(k, 1, g->spill);
    ARG(k, 2, p);
    if ((st = gb_cl_launch(g->ctx, k, 1, 1)) != GB_OK)
        goto fail;
    p.num_segments = total;
    /* Per slot: table, rank, spill, slot ids, dense keys; in chunks the occupancy words too. */
    const cl_mem bufs[] = {h->table, h->occ, h->rank, g->spill, h->slot_ids, dense_keys};
    const cl_mem *b = g->per_slot ? (const cl_mem[]){bufs[0], bufs[2], bufs[3], bufs[4], bufs[5]} : bufs;
    cl_uint nb = g->per_slot ? 5u : 6u;
    k = g->kernels[g->per_slot ? K_HASH_ASSIGN_SLOTS : K_HASH_ASSIGN];
    for (cl_uint i = 0; i < nb; i++)
        GB_CL_TRY(clSetKernelArg(k, i, sizeof(cl_mem), &b[i]), st, fail);
    ARG(k, nb, p);
    st = g->per_slot ? launch(g, k, h->capacity) : gb_cl_launch(g->ctx, k, chunks, 1);
    if (st != GB_OK || (ids && (st = gb_cl_hash_ids(g, h, rec_slot, n, ids)) != GB_OK))
        goto fail;
    *count = total;
fail:
    return st;
}

gb_status gb_cl_hash_ids(gb_cl_graph *g, gb_cl_hash *h, cl_mem rec_slot, uint32_t n, cl_mem ids)
{
    gb_status st = GB_OK;
    cl_kernel k = g->kernels[K_HASH_IDS];
    gb_graph_params p = params(n, h->capacity - 1u, 0, 0);
    if (n == 0)
        return GB_OK;
    ARG(k, 0, rec_slot);
    ARG(k, 1, h->slot_ids);
    ARG(k, 2, ids);
    ARG(k, 3, p);
    st = launch(g, k, n);
fail:
    return st;
}

gb_status gb_cl_hash_lookup(gb_cl_graph *g, gb_cl_hash *h, cl_mem keys, uint32_t n, cl_mem ids)
{
    gb_status st = GB_OK;
    cl_kernel k = g->kernels[K_HASH_LOOKUP];
    gb_graph_params p = params(n, h->capacity - 1u, 0, 0);
    if (n == 0)
        return GB_OK;
    ARG(k, 0, keys);
    ARG(k, 1, h->table);
    ARG(k, 2, h->slot_ids);
    ARG(k, 3, ids);
    ARG(k, 4, p);
    st = launch(g, k, n);
fail:
    return st;
}

gb_status gb_cl_hash_unique(gb_cl_graph *g, cl_mem keys, uint32_t n, uint32_t capacity, gb_cl_hash *h, cl_mem ids,
                            cl_mem dense_keys, uint32_t *count)
{
    gb_status st = GB_OK;
    cl_mem rec_slot = NULL;
    *count = 0;
    if (capacity == 0) {
        capacity = 1;
        while (capacity < 2u * (uint64_t)n && capacity < (1u << 31))
            capacity <<= 1;
    }
    if ((st = scratch(g, S_REC_SLOT, (size_t)n * 4u, &rec_slot)) != GB_OK)
        goto fail;
    /* Full is either a key that found no room (the insert) or no empty slot left (the
     * compaction): both retry with twice the slots. */
    for (;;) {
        if ((st = gb_cl_hash_init(g, capacity, h)) != GB_OK)
            goto fail;
        st = gb_cl_hash_insert(g, h, keys, n, rec_slot);
        if (st == GB_OK)
            st = gb_cl_hash_compact(g, h, rec_slot, n, ids, dense_keys, count);
        if (st != GB_TABLE_FULL)
            break;
        if (capacity >= (1u << 31)) {
            st = gb_errorf(GB_TABLE_FULL, "hash table full at 2^31 slots for %u keys", n);
            goto fail_table;
        }
        capacity <<= 1;
        gb_debugf("hash unique: retrying with %u slots", capacity);
    }
    if (st != GB_OK)
        goto fail_table;
    return GB_OK;
fail_table:
    clFinish(g->ctx->queue);
fail:
    gb_cl_hash_cleanup(g, h);
    return st;
}

gb_status gb_cl_edge_keys(gb_cl_graph *g, cl_mem src, cl_mem dst, uint32_t n, cl_mem keys)
{
    gb_status st = GB_OK;
    cl_kernel k = g->kernels[K_EDGE_KEYS];
    gb_graph_params p = params(n, 0, 0, 0);
    if (n == 0)
        return GB_OK;
    ARG(k, 0, src);
    ARG(k, 1, dst);
    ARG(k, 2, keys);
    ARG(k, 3, p);
    st = launch(g, k, n);
fail:
    return st;
}

/* One level of the scan: tile sums, their scan (recursively, in place), then the tiles. */
static gb_status scan_level(gb_cl_graph *g, cl_mem in, cl_mem out, uint32_t n, cl_mem total)
{
    gb_status st = GB_OK;
    cl_mem sums = NULL;
    size_t L = g->local, tile = L * GB_SCAN_ITEMS;
    uint32_t groups = (uint32_t)((n + tile - 1) / tile);
    gb_graph_params p = params(n, 0, 0, 0);
    cl_mem offsets = g->zero;
    if (groups > 1) {
        if ((st = gb_cl_buffer_create(g->ctx, CL_MEM_READ_WRITE, (size_t)groups * 4u, NULL, &sums)) != GB_OK)
            return st;
        cl_kernel k = g->kernels[K_SCAN_REDUCE];
        ARG(k, 0, in);
        ARG(k, 1, sums);
        GB_CL_TRY(clSetKernelArg(k, 2, L * 4u, NULL), st, fail);
        ARG(k, 3, p);
        if ((st = launch(g, k, (size_t)groups * L)) != GB_OK)
            goto fail;
        /* The tile sums' own total is not needed: it goes to the scratch word. */
        if ((st = scan_level(g, sums, sums, groups, g->total)) != GB_OK)
            goto fail;
        offsets = sums;
    }
    cl_kernel k = g->kernels[K_SCAN_TILE];
    ARG(k, 0, in);
    ARG(k, 1, out);
    ARG(k, 2, offsets);
    ARG(k, 3, total);
    GB_CL_TRY(clSetKernelArg(k, 4, L * 4u, NULL), st, fail);
    ARG(k, 5, p);
    st = launch(g, k, (size_t)groups * L);
fail:
    if (sums) {
        clFinish(g->ctx->queue);
        gb_cl_buffer_release(g->ctx, &sums);
    }
    return st;
}

gb_status gb_cl_scan(gb_cl_graph *g, cl_mem in, cl_mem out, uint32_t n, uint32_t *total)
{
    gb_status st = GB_OK;
    if (total)
        *total = 0;
    if (n == 0)
        return GB_OK;
    cl_mem result = NULL;
    if ((st = gb_cl_buffer_create(g->ctx, CL_MEM_READ_WRITE, 4u, NULL, &result)) != GB_OK)
        return st;
    if ((st = scan_level(g, in, out, n, result)) != GB_OK)
        goto fail;
    if (total)
        st = gb_cl_buffer_read(g->ctx, result, sizeof *total, total);
fail:
    clFinish(g->ctx->queue);
    gb_cl_buffer_release(g->ctx, &result);
    return st;
}

/* Sets the arguments of a CSR kernel: buffers in order, then the parameters and the status
 * word. */
static gb_status csr_args(gb_cl_graph *g, cl_kernel k, int nb, const cl_mem *b, gb_csr_params p)
{
    gb_status st = GB_OK;
    cl_uint i = 0;
    for (; i < (cl_uint)nb; i++)
        GB_CL_TRY(clSetKernelArg(k, i, sizeof(cl_mem), &b[i]), st, fail);
    GB_CL_TRY(clSetKernelArg(k, i++, sizeof p, &p), st, fail);
    GB_CL_TRY(clSetKernelArg(k, i, sizeof(cl_mem), &g->status), st, fail);
fail:
    return st;
}

/* Items a bucket should hold at most, on average, and the segments it may span: its keys and
 * values in (8 B an item), its items out (4 B) and its counters (4 B a segment) then take
 * under 1 MiB, inside one core's L2 cache on the CPUs measured (2 MiB) and most GPUs' L2. */
#define CSR_BUCKET_ITEMS 32768u
#define CSR_BUCKET_SEGMENTS (1u << 16)

/* The plan for n items with sort keys 0..num_segments ("none" being num_segments): buckets of
 * 2^shift keys, as wide as keeps a bucket's expected items (n / (num_segments + 1) per key)
 * within CSR_BUCKET_ITEMS and its keys within CSR_BUCKET_SEGMENTS, wider where more than
 * GB_CSR_MAX_BUCKETS buckets would be needed. The partition's chunks hold 2^chunk_bits items,
 * at least 64 per bucket (and 1024), so that a bucket's pieces average 256 B and a chunk's words
 * (at most 512 KiB) stay in cache while they are partitioned; fewer where a key in a bucket
 * and an index in a chunk would not fit one word together. */
static gb_csr_params csr_plan(uint32_t n, uint32_t num_segments)
{
    gb_csr_params p = {n, num_segments, 0, 1, n, 1, GB_CSR_DIRECT, 0};
    uint64_t keys = (uint64_t)num_segments + 1u;
    while ((num_segments >> p.shift) != 0 && (2u << p.shift) <= CSR_BUCKET_SEGMENTS &&
           ((uint64_t)n << (p.shift + 1u)) <= (uint64_t)CSR_BUCKET_ITEMS * keys)
        p.shift++;
    while ((num_segments >> p.shift) + 1u > GB_CSR_MAX_BUCKETS)
        p.shift++;
    p.buckets = (num_segments >> p.shift) + 1u;
    if (p.buckets > 1u) {
        p.chunk_bits = 10;
        while ((1u << p.chunk_bits) < 64u * p.buckets && p.chunk_bits + p.shift < 32u)
            p.chunk_bits++;
        p.chunk = 1u << p.chunk_bits;
        p.tiles = (uint32_t)(((uint64_t)n + p.chunk - 1u) / p.chunk);
        p.flags = 0;
    }
    return p;
}

double gb_cl_csr_bytes(uint32_t n, uint32_t num_segments)
{
    gb_csr_params p = csr_plan(n, num_segments);
    double offsets = 4.0 * ((double)num_segments + 1.0);
    /* One bucket: the bucket sort reads the ids (4 B; its second read hits the cache) and
     * writes the items (4 B) and the offsets. */
    if (p.flags & GB_CSR_DIRECT)
        return 8.0 * n + offsets;
    /* The partition reads the ids (4 B; again the second read hits the cache) and writes a
     * word per item (4 B) and its piece starts; the bucket sort reads the words (4 B) and two
     * piece starts per bucket and chunk, and writes the items (4 B) and the offsets. Its
     * counters and second read of the words stay in cache. */
    double starts = 4.0 * (double)p.tiles * ((double)p.buckets + 1.0);
    return 8.0 * n + starts + 4.0 * n + 2.0 * starts + 4.0 * n + offsets;
}

gb_status gb_cl_csr_build(gb_cl_graph *g, cl_mem seg, uint32_t n, uint32_t num_segments, cl_mem offsets,
                          cl_mem items, uint32_t *count)
{
    gb_status st = GB_OK;
    uint32_t code = 0, zero = 0;
    if (count)
        *count = 0;
    if (num_segments == UINT32_MAX)
        return gb_errorf(GB_RANGE, "csr: %u segments is more than the ids allow", num_segments);
    if (n == 0)
        return gb_cl_buffer_fill(g->ctx, offsets, &zero, sizeof zero, ((size_t)num_segments + 1u) * 4u);
    gb_csr_params p = csr_plan(n, num_segments);
    cl_mem words = seg, starts = seg;
    if ((st = reset_status(g)) != GB_OK)
        return st;
    /* Both kernels are a serial loop per work-item: work-groups of one, so that a few chunks or
     * buckets still spread over every compute unit (results do not depend on it). */
    if (!(p.flags & GB_CSR_DIRECT)) {
        if ((st = scratch(g, S_CSR_WORDS, (size_t)n * 4u, &words)) != GB_OK ||
            (st = scratch(g, S_CSR_STARTS, (size_t)p.tiles * (p.buckets + 1u) * 4u, &starts)) != GB_OK)
            return st;
        cl_kernel k = g->kernels[K_CSR_PARTITION];
        if ((st = csr_args(g, k, 3, (cl_mem[]){seg, starts, words}, p)) != GB_OK ||
            (st = gb_cl_launch(g->ctx, k, p.tiles, 1)) != GB_OK)
            goto fail;
    }
    cl_kernel k = g->kernels[K_CSR_BUCKET];
    if ((st = csr_args(g, k, 4, (cl_mem[]){starts, words, offsets, items}, p)) != GB_OK ||
        (st = gb_cl_launch(g->ctx, k, p.buckets, 1)) != GB_OK || (st = read_status(g, &code)) != GB_OK)
        goto fail;
    if (code != GB_KERR_OK) {
        st = gb_errorf(GB_RANGE, "csr: a segment id is not below %u", num_segments);
        goto fail;
    }
    if (count) {
        uint32_t total = 0;
        GB_CL_TRY(clEnqueueReadBuffer(g->ctx->queue, offsets, CL_TRUE, (size_t)num_segments * 4u, 4u, &total, 0, NULL,
                                      NULL),
                  st, fail);
        *count = total;
    }
fail:
    clFinish(g->ctx->queue);
    return st;
}

gb_status gb_cl_csr_permute(gb_cl_graph *g, cl_mem in, cl_mem items, uint32_t n, uint32_t words, cl_mem out)
{
    gb_status st = GB_OK;
    cl_kernel k = g->kernels[K_CSR_PERMUTE];
    gb_graph_params p = params(n, 0, 0, words);
    if (n == 0)
        return GB_OK;
    ARG(k, 0, in);
    ARG(k, 1, items);
    ARG(k, 2, out);
    ARG(k, 3, p);
    st = launch(g, k, n);
fail:
    return st;
}

gb_status gb_cl_segmented_sum(gb_cl_graph *g, cl_mem offsets, cl_mem items, uint32_t num_segments, cl_mem values,
                              uint32_t channels, cl_mem out)
{
    gb_status st = GB_OK;
    cl_kernel k = g->kernels[K_SEGSUM];
    gb_graph_params p = params(0, 0, num_segments, channels);
    if (num_segments == 0 || channels == 0)
        return GB_OK;
    ARG(k, 0, offsets);
    ARG(k, 1, items);
    ARG(k, 2, values);
    ARG(k, 3, out);
    ARG(k, 4, p);
    st = launch(g, k, num_segments);
fail:
    return st;
}

gb_status gb_cl_transfer_sweep(gb_cl_graph *g, cl_mem offsets, cl_mem col, cl_mem colbin, cl_mem w, cl_mem x,
                               uint32_t num_voxels, uint32_t bins, cl_mem y)
{
    gb_status st = GB_OK;
    uint32_t code = 0;
    cl_kernel k = g->kernels[K_TRANSFER];
    gb_graph_params p = params(0, 0, num_voxels, bins);
    if (num_voxels == 0 || bins == 0)
        return GB_OK;
    if ((uint64_t)num_voxels * bins > UINT32_MAX)
        return gb_errorf(GB_RANGE, "transfer: %u voxels x %u bins exceed 2^32 entries", num_voxels, bins);
    if ((st = reset_status(g)) != GB_OK)
        return st;
    ARG(k, 0, offsets);
    ARG(k, 1, col);
    ARG(k, 2, colbin);
    ARG(k, 3, w);
    ARG(k, 4, x);
    ARG(k, 5, y);
    ARG(k, 6, p);
    ARG(k, 7, g->status);
    if ((st = launch(g, k, num_voxels)) != GB_OK || (st = read_status(g, &code)) != GB_OK)
        goto fail;
    if (code != GB_KERR_OK)
        st = gb_errorf(GB_RANGE, "transfer: an edge target or bin is out of range (%u voxels, %u bins)", num_voxels,
                       bins);
fail:
    return st;
}
