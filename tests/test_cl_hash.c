/* SPDX-License-Identifier: MIT */
/* Voxel and edge hash tables on the device against the serial reference (tests/support/ref_graph.c).
 * Dense ids are canonical on both sides (the keys in order of fmix64, DESIGN §4: they depend on
 * the set of keys only), so ids, dense keys and counts must be equal exactly; that also makes
 * them bit-identical across runs, work-group sizes, capacities and orders of the keys, and
 * between the two compactions (in chunks and per slot). */
#include "support/cl_fixture.h"

#include <stdlib.h>
#include <string.h>

#include "cl/buffer.h"
#include "cl/graph_kernels.h"
#include "common/hash.h"
#include "common/pack.h"
#include "common/rng.h"
#include "core/alloc.h"
#include "core/log.h"
#include "support/ref_graph.h"

typedef struct result {
    uint32_t *ids;
    uint64_t *dense;
    uint32_t count;
    uint32_t capacity; /* the table's final capacity (after gb_cl_hash_unique's retries) */
    gb_status st;
} result;

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

static void result_free(result *r)
{
    gb_free(r->ids);
    gb_free(r->dense);
    memset(r, 0, sizeof *r);
}

/* Runs insert, compact and lookup of keys[0..n) at a fixed capacity, or with unique set
 * gb_cl_hash_unique from that capacity (0: automatic) with its retries; the lookup must give the
 * same ids as the compaction. */
static result run_device_mode(gb_cl_context *ctx, size_t local, const uint64_t *keys, uint32_t n, uint32_t capacity,
                              int unique, int mode)
{
    result r = {0};
    gb_cl_graph *g = NULL;
    cl_mem kb = NULL, slots = NULL, ids = NULL, dense = NULL, ids2 = NULL;
    gb_cl_hash h = {0};
    r.ids = gb_calloc(n ? n : 1, sizeof *r.ids);
    r.dense = gb_calloc(n ? n : 1, sizeof *r.dense);
    uint32_t *ids_lookup = gb_calloc(n ? n : 1, sizeof *ids_lookup);
    assert_non_null(r.ids);
    assert_non_null(ids_lookup);
    assert_int_equal(gb_cl_graph_create(ctx, local, NULL, &g), GB_OK);
    gb_cl_graph_set_compaction(g, mode);
    assert_int_equal(gb_cl_graph_compaction(g), mode);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 8u, NULL, &kb), GB_OK);
    assert_int_equal(gb_cl_buffer_write(ctx, kb, (size_t)n * 8u, keys), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 4u, NULL, &slots), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 4u, NULL, &ids), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 4u, NULL, &ids2), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 8u, NULL, &dense), GB_OK);
    if (unique) {
        r.st = gb_cl_hash_unique(g, kb, n, capacity, &h, ids, dense, &r.count);
    } else {
        assert_int_equal(gb_cl_hash_init(g, capacity, &h), GB_OK);
        r.st = gb_cl_hash_insert(g, &h, kb, n, slots);
        if (r.st == GB_OK)
            r.st = gb_cl_hash_compact(g, &h, slots, n, ids, dense, &r.count);
    }
    if (r.st == GB_OK) {
        assert_int_equal(gb_cl_hash_lookup(g, &h, kb, n, ids2), GB_OK);
        assert_int_equal(gb_cl_buffer_read(ctx, ids, (size_t)n * 4u, r.ids), GB_OK);
        assert_int_equal(gb_cl_buffer_read(ctx, ids2, (size_t)n * 4u, ids_lookup), GB_OK);
        assert_int_equal(gb_cl_buffer_read(ctx, dense, (size_t)r.count * 8u, r.dense), GB_OK);
        assert_memory_equal(r.ids, ids_lookup, (size_t)n * 4u);
        r.capacity = h.capacity;
    }
    gb_cl_hash_cleanup(g, &h);
    gb_cl_buffer_release(ctx, &dense);
    gb_cl_buffer_release(ctx, &ids2);
    gb_cl_buffer_release(ctx, &ids);
    gb_cl_buffer_release(ctx, &slots);
    gb_cl_buffer_release(ctx, &kb);
    gb_cl_graph_destroy(g);
    gb_free(ids_lookup);
    return r;
}

/* run_device_mode with both compactions (in chunks, the CPUs', and per slot, the GPUs'): the
 * same status, count, capacity, ids and dense keys; returns the first. */
static result run_device_as(gb_cl_context *ctx, size_t local, const uint64_t *keys, uint32_t n, uint32_t capacity,
                            int unique)
{
    result r = run_device_mode(ctx, local, keys, n, capacity, unique, GB_CL_COMPACT_CHUNKS);
    result q = run_device_mode(ctx, local, keys, n, capacity, unique, GB_CL_COMPACT_SLOTS);
    assert_int_equal(q.st, r.st);
    if (r.st == GB_OK) {
        assert_int_equal(q.count, r.count);
        assert_int_equal(q.capacity, r.capacity);
        assert_memory_equal(q.ids, r.ids, (size_t)n * 4u);
        if (r.count)
            assert_memory_equal(q.dense, r.dense, (size_t)r.count * 8u);
    }
    result_free(&q);
    return r;
}

/* capacity 0 means gb_cl_hash_unique (automatic size and retries). */
static result run_device(gb_cl_context *ctx, size_t local, const uint64_t *keys, uint32_t n, uint32_t capacity)
{
    return run_device_as(ctx, local, keys, n, capacity, capacity == 0);
}

/* Device result against the reference (its full status at the device's capacity): counts, ids
 * and dense keys equal, and the ids a bijection onto 0..count-1. */
static void check_against_ref(const uint64_t *keys, uint32_t n, const result *r)
{
    uint32_t *ids = gb_calloc(n ? n : 1, sizeof *ids);
    uint64_t *dense = gb_calloc(n ? n : 1, sizeof *dense);
    uint32_t count = 0;
    assert_int_equal(r->st, GB_OK);
    assert_int_equal(gb_ref_unique(keys, n, r->capacity, ids, dense, &count), GB_OK);
    assert_int_equal(r->count, count);
    assert_memory_equal(r->ids, ids, (size_t)n * 4u);
    if (count)
        assert_memory_equal(r->dense, dense, (size_t)count * 8u);
    /* A bijection: every keyed record's id names its key, and the dense keys are distinct. */
    for (uint32_t i = 0; i < n; i++)
        if (keys[i] != GB_KEY_EMPTY) {
            assert_true(r->ids[i] < r->count);
            assert_true(r->dense[r->ids[i]] == keys[i]);
        }
    memcpy(dense, r->dense, (size_t)count * 8u);
    qsort(dense, count, sizeof *dense, cmp_u64);
    for (uint32_t j = 1; j < count; j++)
        assert_true(dense[j - 1] < dense[j]);
    gb_free(ids);
    gb_free(dense);
}

/* n keys drawn (with many duplicates) from `distinct` random voxel keys. */
static uint64_t *random_keys(uint32_t n, uint32_t distinct, uint64_t seed)
{
    uint64_t *pool = gb_malloc_array(distinct, sizeof *pool);
    uint64_t *keys = gb_malloc_array(n ? n : 1, sizeof *keys);
    assert_non_null(pool);
    assert_non_null(keys);
    for (uint32_t i = 0; i < distinct; i++) {
        uint64_t r = gb_mix64(seed * 0x9e3779b97f4a7c15ULL + i);
        int32_t ix = (int32_t)(r & 0x7fff) - 16384, iy = (int32_t)((r >> 15) & 0x7fff) - 16384;
        int32_t iz = (int32_t)((r >> 30) & 0x7fff) - 16384;
        pool[i] = gb_voxel_key_pack(ix, iy, iz, (uint32_t)(r >> 45) & 15u, (uint32_t)((r >> 49) % 31u),
                                    (uint32_t)(r >> 54) & 1023u);
    }
    for (uint32_t i = 0; i < n; i++) {
        /* The first `distinct` records take every pool key once, so the count is known. */
        uint32_t j = i < distinct ? i : (uint32_t)(gb_mix64(seed ^ (0xabcdefULL + i)) % distinct);
        keys[i] = pool[j];
    }
    /* Shuffle, so that the records' order is neither the pool's nor the table's. */
    for (uint32_t i = n; i > 1; i--) {
        uint32_t j = (uint32_t)(gb_mix64(seed + 77u * i) % i);
        uint64_t t = keys[i - 1];
        keys[i - 1] = keys[j];
        keys[j] = t;
    }
    gb_free(pool);
    return keys;
}

static void test_voxel_insert_matches_host_random_loads(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* Load factors 0.25, 0.5, 0.9 of a 2^16 table (2^12 on Oclgrind: 4 chunks of the
     * compaction); 4 records per distinct key on average. */
    const double loads[] = {0.25, 0.5, 0.9};
    const uint32_t cap = gb_cl_fixture_simulated(ctx) ? 1u << 12 : 1u << 16;
    for (int l = 0; l < 3; l++) {
        uint32_t distinct = (uint32_t)(loads[l] * cap);
        uint32_t n = distinct * 4u + 13u;
        uint64_t *keys = random_keys(n, distinct, 100u + (uint64_t)l);
        result r = run_device(ctx, 64, keys, n, cap);
        check_against_ref(keys, n, &r);
        assert_int_equal(r.count, distinct);
        result_free(&r);
        gb_free(keys);
    }
}

static void test_voxel_insert_bit_identical_across_runs_and_local_sizes(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* n is not a multiple of any local size; a tenth of the keys and of the capacities on
     * Oclgrind. */
    const int sim = gb_cl_fixture_simulated(ctx);
    const uint32_t n = sim ? 5001 : 50001, distinct = sim ? 2000 : 20000, cap = sim ? 1u << 12 : 1u << 15;
    uint64_t *keys = random_keys(n, distinct, 7);
    result r0 = run_device(ctx, 64, keys, n, cap);
    check_against_ref(keys, n, &r0);
    const size_t locals[] = {64, 1, 8, 256};
    for (int i = 0; i < 4; i++) {
        result r = run_device(ctx, locals[i], keys, n, cap);
        assert_int_equal(r.st, GB_OK);
        assert_int_equal(r.count, r0.count);
        assert_memory_equal(r.ids, r0.ids, (size_t)n * 4u);
        assert_memory_equal(r.dense, r0.dense, (size_t)r.count * 8u);
        result_free(&r);
    }
    /* Other capacities (a larger table, and gb_cl_hash_unique's own size): the same ids. */
    const uint32_t caps[] = {4u * cap, 0};
    for (int i = 0; i < 2; i++) {
        result r = run_device(ctx, 64, keys, n, caps[i]);
        assert_int_equal(r.st, GB_OK);
        assert_int_equal(r.count, r0.count);
        assert_memory_equal(r.ids, r0.ids, (size_t)n * 4u);
        assert_memory_equal(r.dense, r0.dense, (size_t)r.count * 8u);
        result_free(&r);
    }
    /* The same keys in reverse order: the same dense keys, and each record the same id (the
     * ids depend on the set of keys, not on their order or on which record came first). */
    uint64_t *rev = gb_malloc_array(n, sizeof *rev);
    assert_non_null(rev);
    for (uint32_t i = 0; i < n; i++)
        rev[i] = keys[n - 1u - i];
    result r = run_device(ctx, 64, rev, n, cap);
    assert_int_equal(r.st, GB_OK);
    assert_int_equal(r.count, r0.count);
    assert_memory_equal(r.dense, r0.dense, (size_t)r.count * 8u);
    for (uint32_t i = 0; i < n; i++)
        assert_int_equal(r.ids[i], r0.ids[n - 1u - i]);
    result_free(&r);
    gb_free(rev);
    result_free(&r0);
    gb_free(keys);
}

static void test_voxel_insert_reports_full_table_and_unique_retries(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    const uint32_t n = 3000, distinct = 1500;
    uint64_t *keys = random_keys(n, distinct, 11);
    /* 1024 slots cannot hold 1500 keys: reported, never a hang. */
    result r = run_device(ctx, 64, keys, n, 1024);
    assert_int_equal(r.st, GB_TABLE_FULL);
    result_free(&r);
    /* Exactly full (1024 distinct keys in 1024 slots): every key finds room (the probe visits
     * every slot, so the insert passes), but with no empty slot no cluster has a first slot:
     * the compaction reports the table full, without hanging, as the reference does. */
    uint64_t *full = random_keys(2048, 1024, 12);
    r = run_device(ctx, 64, full, 2048, 1024);
    assert_int_equal(r.st, GB_TABLE_FULL);
    result_free(&r);
    {
        uint32_t *rid = gb_malloc_array(2048, sizeof *rid), rc = 0;
        uint64_t *rd = gb_malloc_array(2048, sizeof *rd);
        assert_non_null(rid);
        assert_non_null(rd);
        assert_int_equal(gb_ref_unique(full, 2048, 1024, rid, rd, &rc), GB_TABLE_FULL);
        gb_free(rid);
        gb_free(rd);
    }
    /* gb_cl_hash_unique given those 1024 slots retries with 2048 (the compaction's full status
     * is retried like the insert's). */
    r = run_device_as(ctx, 64, full, 2048, 1024, 1);
    check_against_ref(full, 2048, &r);
    assert_int_equal(r.capacity, 2048);
    assert_int_equal(r.count, 1024);
    result_free(&r);
    gb_free(full);
    /* The caller's retry: gb_cl_hash_unique doubles until it fits, nothing dropped. */
    r = run_device(ctx, 64, keys, n, 0);
    check_against_ref(keys, n, &r);
    assert_int_equal(r.count, distinct);
    result_free(&r);
    gb_free(keys);
}

/* keys whose home slots (in a table of mask+1) are in [lo, hi], found by searching edge keys
 * from c0 on; returns the next c to try. */
static uint32_t keys_homed(uint64_t *out, uint32_t m, uint32_t mask, uint32_t lo, uint32_t hi, uint32_t c0)
{
    uint32_t found = 0, c = c0;
    for (; found < m; c++) {
        uint64_t k = gb_edge_key_pack(c, c * 3u + 1u);
        uint32_t s = gb_hash_slot(k, mask);
        if (s >= lo && s <= hi)
            out[found++] = k;
    }
    return c;
}

/* m keys, the j-th homed at slot first + j of a table of mask+1 slots (searched as keys_homed). */
static void keys_homed_each(uint64_t *out, uint32_t m, uint32_t mask, uint32_t first)
{
    uint32_t c = 0;
    for (uint32_t j = 0; j < m; j++)
        c = keys_homed(&out[j], 1, mask, (first + j) & mask, (first + j) & mask, c);
}

static void test_voxel_insert_adversarial_keys(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* On Oclgrind, where every probe is simulated: 1000 records for chains of 300 keys, and a
     * cluster over a whole chunk without the quadratic probing (below). */
    const int sim = gb_cl_fixture_simulated(ctx);
    const uint32_t n = sim ? 4100 : 20000;
    uint64_t *keys = gb_malloc_array(n, sizeof *keys);
    assert_non_null(keys);
    /* All equal: one id, every record gets it. */
    for (uint32_t i = 0; i < n; i++)
        keys[i] = gb_voxel_key_pack(5, -6, 7, 3, 2, 1);
    result r = run_device(ctx, 64, keys, n, 1u << 15);
    check_against_ref(keys, n, &r);
    assert_int_equal(r.count, 1);
    result_free(&r);
    /* 600 distinct keys (300 on Oclgrind) that all hash to slot 0 of a 4096-slot table (the
     * longest probe chain linear probing can get), each repeated; then as many that all hash to
     * its last slot: one cluster that wraps, all but one of its keys spilled past the end into
     * slots 0, 1, ... */
    const uint32_t mask = 4095, m = sim ? 300 : 600, homes[2] = {0, mask}, nm = sim ? 1000 : n;
    for (int h = 0; h < 2; h++) {
        keys_homed(keys, m, mask, homes[h], homes[h], 0);
        for (uint32_t i = m; i < nm; i++)
            keys[i] = keys[(i * 7919u) % m];
        r = run_device(ctx, 64, keys, nm, mask + 1u);
        check_against_ref(keys, nm, &r);
        assert_int_equal(r.count, m);
        result_free(&r);
    }
    /* 2100 keys homed at slot 0 of an 8192-slot table, with 2000 random ones: the cluster from
     * slot 0 covers the compaction's whole second chunk of 1024 slots (a chunk that owns no
     * cluster start) and runs into the third, and the random keys make short clusters beside
     * it in the chunks' vector path. On Oclgrind 1100 keys homed one at each slot from 1023,
     * the first chunk's last, cover the second chunk the same way, with 500 random keys and
     * no repeated records. */
    {
        const uint32_t mask2 = 8191, m2 = sim ? 1100 : 2100, extra = sim ? 500 : 2000, used = sim ? m2 + extra : n;
        if (sim)
            keys_homed_each(keys, m2, mask2, 1023);
        else
            keys_homed(keys, m2, mask2, 0, 0, 0);
        uint64_t *rnd = random_keys(extra, extra, 31);
        for (uint32_t i = 0; i < extra; i++)
            keys[m2 + i] = rnd[i];
        gb_free(rnd);
        for (uint32_t i = m2 + extra; i < used; i++)
            keys[i] = keys[(i * 7919u) % (m2 + extra)];
        r = run_device(ctx, 64, keys, used, mask2 + 1u);
        check_against_ref(keys, used, &r);
        result_free(&r);
    }
    gb_free(keys);
}

static void test_voxel_insert_wrap_around_cluster(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* A 64-slot table: 7 keys homed at its last two slots (62, 63) run over the end into slots
     * 0..4, where 3 keys homed at 0..2 join them behind, in slots 5..7, so one cluster wraps
     * around; 5 keys homed at 20..40 make other clusters. */
    const uint32_t mask = 63;
    uint64_t keys[3 * 15];
    uint32_t c = keys_homed(keys, 7, mask, 62, 63, 0);
    c = keys_homed(keys + 7, 3, mask, 0, 2, c);
    keys_homed(keys + 10, 5, mask, 20, 40, c);
    /* Each key three times, in an order that is not the insertion order of the clusters. */
    for (uint32_t i = 15; i < 45; i++)
        keys[i] = keys[(i * 7u) % 15u];
    for (uint32_t l = 0; l < 2; l++) {
        result r = run_device(ctx, l ? 1 : 64, keys, 45, mask + 1u);
        check_against_ref(keys, 45, &r);
        assert_int_equal(r.count, 15);
        /* The order of fmix64 is that of the home slots: the keys homed at 0..2 get ids 0..2,
         * those at 20..40 ids 3..7, those at 62 and 63 the last, 8..14, although 5 of them lie
         * in slots 0..4 (the spill that the ranks of slots 5..63 are corrected by). */
        for (uint32_t i = 0; i < 15; i++) {
            uint32_t lo = i < 7 ? 8u : (i < 10 ? 0u : 3u), hi = i < 7 ? 14u : (i < 10 ? 2u : 7u);
            assert_true(r.ids[i] >= lo && r.ids[i] <= hi);
        }
        result_free(&r);
    }
    /* The reversed order gives the same ids. */
    uint64_t rev[45];
    for (uint32_t i = 0; i < 45; i++)
        rev[i] = keys[44u - i];
    result a = run_device(ctx, 64, keys, 45, mask + 1u), b = run_device(ctx, 64, rev, 45, mask + 1u);
    assert_int_equal(a.st, GB_OK);
    assert_int_equal(b.st, GB_OK);
    assert_memory_equal(a.dense, b.dense, 15u * 8u);
    result_free(&a);
    result_free(&b);
}

static void test_voxel_insert_empty_one_and_no_key(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    result r = run_device(ctx, 64, NULL, 0, 16);
    assert_int_equal(r.st, GB_OK);
    assert_int_equal(r.count, 0);
    result_free(&r);
    uint64_t one = gb_voxel_key_pack(0, 0, 0, 0, 0, 0);
    /* One key fills a one-slot table: full (no empty slot), reported. */
    r = run_device(ctx, 64, &one, 1, 1);
    assert_int_equal(r.st, GB_TABLE_FULL);
    result_free(&r);
    r = run_device(ctx, 64, &one, 1, 2);
    check_against_ref(&one, 1, &r);
    assert_int_equal(r.count, 1);
    assert_int_equal(r.ids[0], 0);
    result_free(&r);
    /* GB_KEY_EMPTY means "no key": it gets GB_ID_NONE and takes no slot. */
    uint64_t mixed[5] = {GB_KEY_EMPTY, one, GB_KEY_EMPTY, gb_voxel_key_pack(1, 0, 0, 0, 0, 0), one};
    r = run_device(ctx, 8, mixed, 5, 4);
    check_against_ref(mixed, 5, &r);
    assert_int_equal(r.count, 2);
    assert_int_equal(r.ids[0], GB_ID_NONE);
    assert_int_equal(r.ids[1], 0);
    assert_int_equal(r.ids[4], 0);
    result_free(&r);
}

static void test_voxel_insert_keys_at_packing_limits(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* Every combination of the extreme field values: all valid, all distinct, none the sentinel. */
    const int32_t c[2] = {GB_PACK_COORD_MIN, GB_PACK_COORD_MAX};
    const uint32_t lv[2] = {0, GB_PACK_LEVEL_MAX}, bk[2] = {0, GB_PACK_BUCKET_MAX}, mt[2] = {0, GB_PACK_MATERIAL_MAX};
    uint64_t keys[128];
    uint32_t n = 0;
    for (int a = 0; a < 64; a++) {
        uint64_t k = gb_voxel_key_pack(c[a & 1], c[(a >> 1) & 1], c[(a >> 2) & 1], lv[(a >> 3) & 1], bk[(a >> 4) & 1],
                                       mt[(a >> 5) & 1]);
        assert_true(k != GB_KEY_EMPTY);
        keys[n++] = k;
        keys[n++] = k;
    }
    result r = run_device(ctx, 64, keys, n, 128);
    check_against_ref(keys, n, &r);
    assert_int_equal(r.count, 64);
    result_free(&r);
}

static void test_edge_insert_matches_host(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    const uint32_t n = gb_cl_fixture_simulated(ctx) ? 3001 : 30011, nv = 700; /* a tenth on Oclgrind */
    uint32_t *src = gb_malloc_array(n, 4), *dst = gb_malloc_array(n, 4);
    uint64_t *keys = gb_malloc_array(n, 8), *dev_keys = gb_malloc_array(n, 8);
    assert_non_null(src);
    assert_non_null(dst);
    assert_non_null(keys);
    assert_non_null(dev_keys);
    for (uint32_t i = 0; i < n; i++) {
        uint64_t r = gb_mix64(i + 99u);
        src[i] = (uint32_t)(r % nv);
        /* A few targets per source (repeated edges are the point, DESIGN §4); some records have none. */
        dst[i] = (r >> 40) % 17u == 0 ? GB_ID_NONE : (src[i] * 31u + (uint32_t)((r >> 20) % 5u)) % nv;
        keys[i] = dst[i] == GB_ID_NONE ? GB_KEY_EMPTY : gb_edge_key_pack(src[i], dst[i]);
    }
    gb_cl_graph *g = NULL;
    cl_mem sb = NULL, db = NULL, kb = NULL;
    assert_int_equal(gb_cl_graph_create(ctx, 64, NULL, &g), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, n * 4u, src, &sb), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, n * 4u, dst, &db), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, n * 8u, NULL, &kb), GB_OK);
    assert_int_equal(gb_cl_edge_keys(g, sb, db, n, kb), GB_OK);
    assert_int_equal(gb_cl_buffer_read(ctx, kb, n * 8u, dev_keys), GB_OK);
    assert_memory_equal(dev_keys, keys, n * 8u);
    gb_cl_buffer_release(ctx, &kb);
    gb_cl_buffer_release(ctx, &db);
    gb_cl_buffer_release(ctx, &sb);
    gb_cl_graph_destroy(g);
    result r = run_device(ctx, 64, keys, n, 0);
    check_against_ref(keys, n, &r);
    result_free(&r);
    gb_free(src);
    gb_free(dst);
    gb_free(keys);
    gb_free(dev_keys);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_voxel_insert_matches_host_random_loads),
        cmocka_unit_test(test_voxel_insert_bit_identical_across_runs_and_local_sizes),
        cmocka_unit_test(test_voxel_insert_reports_full_table_and_unique_retries),
        cmocka_unit_test(test_voxel_insert_adversarial_keys),
        cmocka_unit_test(test_voxel_insert_wrap_around_cluster),
        cmocka_unit_test(test_voxel_insert_empty_one_and_no_key),
        cmocka_unit_test(test_voxel_insert_keys_at_packing_limits),
        cmocka_unit_test(test_edge_insert_matches_host),
    };
    return cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
}
