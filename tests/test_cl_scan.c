/* SPDX-License-Identifier: MIT */
/* The work-efficient scan, CSR build, permute, segmented sums and the transfer sweep against the
 * serial reference (tests/support/ref_graph.c). Integer results are compared exactly; float sums
 * run in the same order as the reference and are compared bit for bit, except the transfer sweep,
 * whose products the OpenCL compiler may contract into FMAs (so a tolerance there, and bit
 * identity only between device runs). */
#include "support/cl_fixture.h"

#include <math.h>
#include <string.h>

#include "cl/buffer.h"
#include "cl/graph_kernels.h"
#include "common/pack.h"
#include "common/rng.h"
#include "core/alloc.h"
#include "support/ref_graph.h"

static cl_mem upload(gb_cl_context *ctx, const void *data, size_t bytes)
{
    cl_mem b = NULL;
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, bytes, NULL, &b), GB_OK);
    if (bytes)
        assert_int_equal(gb_cl_buffer_write(ctx, b, bytes, data), GB_OK);
    return b;
}

static void test_scan_matches_host(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* Sizes around tile boundaries (a tile is local × GB_SCAN_ITEMS: 1024 at local 8) and a
     * three-level size (at local 8). On Oclgrind sizes up to 20000: several tiles at local 64,
     * two levels at local 8, three at local 1, which runs them all there. */
    const int sim = gb_cl_fixture_simulated(ctx);
    const uint32_t sizes_pocl[] = {0, 1, 2, 63, 1023, 1024, 1025, 4097, 100003, (1u << 20) + 7u};
    const uint32_t sizes_sim[] = {0, 1, 2, 63, 1023, 1024, 1025, 4097, 8193, 20000};
    const uint32_t *sizes = sim ? sizes_sim : sizes_pocl;
    _Static_assert(sizeof sizes_sim == sizeof sizes_pocl, "as many sizes on both");
    const size_t locals[] = {64, 8, 256, 1};
    uint32_t maxn = sim ? 20000u : (1u << 20) + 7u;
    uint32_t *in = gb_malloc_array(maxn, 4), *ref = gb_malloc_array(maxn, 4), *out = gb_malloc_array(maxn, 4);
    assert_non_null(in);
    assert_non_null(ref);
    assert_non_null(out);
    for (uint32_t i = 0; i < maxn; i++)
        in[i] = (uint32_t)(gb_mix64(i) % 5u);
    for (int l = 0; l < 4; l++) {
        gb_cl_graph *g = NULL;
        assert_int_equal(gb_cl_graph_create(ctx, locals[l], NULL, &g), GB_OK);
        for (size_t s = 0; s < sizeof sizes_pocl / sizeof sizes_pocl[0]; s++) {
            uint32_t n = sizes[s];
            if (locals[l] == 1 && n > 5000 && !sim)
                continue; /* a local size of 1 is only a correctness case */
            cl_mem a = upload(ctx, in, (size_t)n * 4u), b = NULL;
            assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 4u, NULL, &b), GB_OK);
            uint32_t total = 123, rt = gb_ref_scan(in, ref, n);
            assert_int_equal(gb_cl_scan(g, a, b, n, &total), GB_OK);
            assert_int_equal(total, rt);
            assert_int_equal(gb_cl_buffer_read(ctx, b, (size_t)n * 4u, out), GB_OK);
            if (n)
                assert_memory_equal(out, ref, (size_t)n * 4u);
            /* In place. */
            assert_int_equal(gb_cl_scan(g, a, a, n, &total), GB_OK);
            assert_int_equal(gb_cl_buffer_read(ctx, a, (size_t)n * 4u, out), GB_OK);
            if (n)
                assert_memory_equal(out, ref, (size_t)n * 4u);
            gb_cl_buffer_release(ctx, &b);
            gb_cl_buffer_release(ctx, &a);
        }
        gb_cl_graph_destroy(g);
    }
    gb_free(in);
    gb_free(ref);
    gb_free(out);
}

/* Builds the CSR of seg on the device and checks offsets and items against the stable reference. */
static void check_csr(gb_cl_context *ctx, gb_cl_graph *g, const uint32_t *seg, uint32_t n, uint32_t ns)
{
    uint32_t *ro = gb_malloc_array(ns + 1u, 4), *ri = gb_malloc_array(n ? n : 1, 4);
    uint32_t *dof = gb_malloc_array(ns + 1u, 4), *di = gb_malloc_array(n ? n : 1, 4);
    assert_non_null(ro);
    assert_non_null(ri);
    assert_non_null(dof);
    assert_non_null(di);
    uint32_t rc = gb_ref_csr(seg, n, ns, ro, ri), dc = 0;
    cl_mem sb = upload(ctx, seg, (size_t)n * 4u), ob = NULL, ib = NULL;
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, ((size_t)ns + 1u) * 4u, NULL, &ob), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 4u, NULL, &ib), GB_OK);
    assert_int_equal(gb_cl_csr_build(g, sb, n, ns, ob, ib, &dc), GB_OK);
    assert_int_equal(dc, rc);
    assert_int_equal(gb_cl_buffer_read(ctx, ob, ((size_t)ns + 1u) * 4u, dof), GB_OK);
    assert_int_equal(gb_cl_buffer_read(ctx, ib, (size_t)dc * 4u, di), GB_OK);
    assert_memory_equal(dof, ro, ((size_t)ns + 1u) * 4u);
    if (dc)
        assert_memory_equal(di, ri, (size_t)dc * 4u);
    gb_cl_buffer_release(ctx, &ib);
    gb_cl_buffer_release(ctx, &ob);
    gb_cl_buffer_release(ctx, &sb);
    gb_free(ro);
    gb_free(ri);
    gb_free(dof);
    gb_free(di);
}

/* The partition into buckets and the per-bucket counting sort (graph/csr.cl): inputs of many
 * chunks and buckets, and the shapes that stress them (seg has room for n ids). n = 300007,
 * ns = 150001, pow2 = 65536 and sparse = 400009 on PoCL; on Oclgrind a quarter of that or less
 * (70001, 35001, 16384, 80021), still several buckets over many chunks. */
static void check_csr_buckets(gb_cl_context *ctx, gb_cl_graph *g, uint32_t *seg, uint32_t n, uint32_t ns,
                              uint32_t pow2, uint32_t sparse)
{
    /* Half the ids in record order, half at random: about two items per segment (19 buckets
     * over 147 chunks on PoCL, 3 over 69 on Oclgrind); some items without a segment. */
    for (uint32_t i = 0; i < n; i++) {
        uint64_t r = gb_mix64(i + 77u);
        seg[i] = (r & 1u) ? (i / 2u) % ns : (uint32_t)((r >> 8) % ns);
        if (r % 101u == 0)
            seg[i] = GB_ID_NONE;
    }
    check_csr(ctx, g, seg, n, ns);
    /* Most items in the first bucket: one bucket far over its cache-sized share. */
    for (uint32_t i = 0; i < n; i++) {
        uint64_t r = gb_mix64(i + 5u);
        seg[i] = r % 10u ? (uint32_t)((r >> 8) % 100u) : (uint32_t)((r >> 8) % ns);
    }
    check_csr(ctx, g, seg, n, ns);
    /* A single huge segment, the last one (its bucket also holds the "none" key). */
    for (uint32_t i = 0; i < n; i++)
        seg[i] = ns - 1u;
    check_csr(ctx, g, seg, n, ns);
    /* Every item without a segment. */
    for (uint32_t i = 0; i < n; i++)
        seg[i] = GB_ID_NONE;
    check_csr(ctx, g, seg, n, ns);
    /* Sorted and reversed ids; a power-of-two segment count, whose "none" key starts a bucket
     * of its own. */
    for (uint32_t i = 0; i < n; i++)
        seg[i] = (uint32_t)((uint64_t)i * pow2 / n);
    check_csr(ctx, g, seg, n, pow2);
    for (uint32_t i = 0; i < n; i++)
        seg[i] = (uint32_t)((uint64_t)(n - 1u - i) * ns / n);
    check_csr(ctx, g, seg, n, ns);
    /* One segment (a single bucket, sorted without the partition). */
    for (uint32_t i = 0; i < n; i++)
        seg[i] = gb_mix64(i) % 7u ? 0u : GB_ID_NONE;
    check_csr(ctx, g, seg, n, 1);
    /* Fewer items than one chunk over many sparse segments (several buckets, one chunk), and a
     * few items over several chunks. */
    for (uint32_t i = 0; i < n; i++)
        seg[i] = (uint32_t)(gb_mix64(i + 9u) % sparse);
    check_csr(ctx, g, seg, 500, sparse);
    check_csr(ctx, g, seg, 5000, sparse);
}

static void test_csr_build_matches_host(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* On Oclgrind a tenth of the items and segments, two of the local sizes, and the bucket
     * shapes at a smaller size, at the first. */
    const int sim = gb_cl_fixture_simulated(ctx);
    const uint32_t n = sim ? 4001 : 40009, ns = sim ? 301 : 3001, bucket_n = sim ? 70001 : 300007;
    uint32_t *seg = gb_malloc_array(bucket_n, 4);
    assert_non_null(seg);
    /* The CSR kernels run in work-groups of one whatever the graph's local size: the results
     * must not depend on it either way. */
    const size_t locals[] = {64, 1, 8, 256};
    for (int l = 0; l < (sim ? 2 : 4); l++) {
        gb_cl_graph *g = NULL;
        assert_int_equal(gb_cl_graph_create(ctx, locals[l], NULL, &g), GB_OK);
        /* Random segments, some items without one. */
        for (uint32_t i = 0; i < n; i++) {
            uint64_t r = gb_mix64(i * 3u + 1u);
            seg[i] = r % 23u == 0 ? GB_ID_NONE : (uint32_t)((r >> 8) % ns);
        }
        check_csr(ctx, g, seg, n, ns);
        /* One huge segment (all records in one voxel: every item in one bucket) and empty segments. */
        for (uint32_t i = 0; i < n; i++)
            seg[i] = 17u;
        check_csr(ctx, g, seg, n, ns);
        /* Empty input, one item, one segment. */
        check_csr(ctx, g, seg, 0, ns);
        check_csr(ctx, g, seg, 1, 18);
        if (sim && l == 0)
            check_csr_buckets(ctx, g, seg, bucket_n, 35001, 16384, 80021);
        else if (!sim)
            check_csr_buckets(ctx, g, seg, bucket_n, 150001, 65536, 400009);
        gb_cl_graph_destroy(g);
    }
    gb_free(seg);
}

static void test_csr_build_rejects_bad_segment(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    gb_cl_graph *g = NULL;
    uint32_t seg[3] = {0, 5, 1};
    assert_int_equal(gb_cl_graph_create(ctx, 64, NULL, &g), GB_OK);
    cl_mem sb = upload(ctx, seg, sizeof seg), ob = NULL, ib = NULL;
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, 4u * 4u, NULL, &ob), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, 3u * 4u, NULL, &ib), GB_OK);
    assert_int_equal(gb_cl_csr_build(g, sb, 3, 3, ob, ib, NULL), GB_RANGE);
    gb_cl_buffer_release(ctx, &ib);
    gb_cl_buffer_release(ctx, &ob);
    gb_cl_buffer_release(ctx, &sb);
    /* An id just out of range, and one far out, among many buckets (the partition's check: 4
     * buckets on PoCL, 2 at the size used on Oclgrind). */
    const int sim = gb_cl_fixture_simulated(ctx);
    const uint32_t n = sim ? 40003 : 100003, ns = sim ? 20001 : 50001;
    uint32_t *big = gb_malloc_array(n, 4);
    assert_non_null(big);
    for (uint32_t i = 0; i < n; i++)
        big[i] = (uint32_t)(gb_mix64(i) % ns);
    for (int c = 0; c < 2; c++) {
        big[n / 3u] = c ? 0xfffffffeu : ns;
        sb = upload(ctx, big, (size_t)n * 4u);
        assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, ((size_t)ns + 1u) * 4u, NULL, &ob), GB_OK);
        assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 4u, NULL, &ib), GB_OK);
        assert_int_equal(gb_cl_csr_build(g, sb, n, ns, ob, ib, NULL), GB_RANGE);
        gb_cl_buffer_release(ctx, &ib);
        gb_cl_buffer_release(ctx, &ob);
        gb_cl_buffer_release(ctx, &sb);
    }
    gb_free(big);
    gb_cl_graph_destroy(g);
}

/* Segmented sums of random floats (wide dynamic range, so that summation order would show). */
static void run_segsum(gb_cl_context *ctx, size_t local, const uint32_t *seg, uint32_t n, uint32_t ns,
                       const float *values, uint32_t C, float *out)
{
    gb_cl_graph *g = NULL;
    assert_int_equal(gb_cl_graph_create(ctx, local, NULL, &g), GB_OK);
    cl_mem sb = upload(ctx, seg, (size_t)n * 4u), vb = upload(ctx, values, (size_t)n * C * 4u);
    cl_mem ob = NULL, ib = NULL, yb = NULL;
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, ((size_t)ns + 1u) * 4u, NULL, &ob), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)n * 4u, NULL, &ib), GB_OK);
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)ns * C * 4u, NULL, &yb), GB_OK);
    assert_int_equal(gb_cl_csr_build(g, sb, n, ns, ob, ib, NULL), GB_OK);
    assert_int_equal(gb_cl_segmented_sum(g, ob, ib, ns, vb, C, yb), GB_OK);
    assert_int_equal(gb_cl_buffer_read(ctx, yb, (size_t)ns * C * 4u, out), GB_OK);
    gb_cl_buffer_release(ctx, &yb);
    gb_cl_buffer_release(ctx, &ib);
    gb_cl_buffer_release(ctx, &ob);
    gb_cl_buffer_release(ctx, &vb);
    gb_cl_buffer_release(ctx, &sb);
    gb_cl_graph_destroy(g);
}

static void test_segmented_sum_bit_identical_to_host(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    const int sim = gb_cl_fixture_simulated(ctx); /* a tenth of the items on Oclgrind */
    const uint32_t n = sim ? 3001 : 30001, ns = sim ? 120 : 1200, C = 3;
    uint32_t *seg = gb_malloc_array(n, 4), *offs = gb_malloc_array(ns + 1u, 4), *items = gb_malloc_array(n, 4);
    float *values = gb_malloc_array((size_t)n * C, 4), *ref = gb_malloc_array((size_t)ns * C, 4);
    float *out = gb_malloc_array((size_t)ns * C, 4), *out2 = gb_malloc_array((size_t)ns * C, 4);
    assert_non_null(seg);
    assert_non_null(out2);
    for (uint32_t i = 0; i < n; i++) {
        uint64_t r = gb_mix64(i + 5u);
        seg[i] = (uint32_t)(r % ns);
        for (uint32_t c = 0; c < C; c++)
            values[(size_t)i * C + c] = ldexpf((float)((r >> (8 + 8 * c)) & 0xffu) - 100.0f, (int)((r >> 40) % 30u) - 15);
    }
    gb_ref_csr(seg, n, ns, offs, items);
    gb_ref_segmented_sum(offs, items, ns, values, C, ref);
    run_segsum(ctx, 64, seg, n, ns, values, C, out);
    /* Same additions in the same order: bit-identical (memcmp, not a tolerance). */
    assert_memory_equal(out, ref, (size_t)ns * C * 4u);
    run_segsum(ctx, 8, seg, n, ns, values, C, out2);
    assert_memory_equal(out2, ref, (size_t)ns * C * 4u);
    gb_free(seg);
    gb_free(offs);
    gb_free(items);
    gb_free(values);
    gb_free(ref);
    gb_free(out);
    gb_free(out2);
}

static void run_transfer(gb_cl_context *ctx, size_t local, const uint32_t *offs, const uint32_t *col,
                         const uint32_t *colbin, const float *w, const float *x, uint32_t nv, uint32_t B, uint32_t ne,
                         float *y)
{
    gb_cl_graph *g = NULL;
    assert_int_equal(gb_cl_graph_create(ctx, local, NULL, &g), GB_OK);
    cl_mem ob = upload(ctx, offs, ((size_t)nv + 1u) * 4u), cb = upload(ctx, col, (size_t)ne * 4u);
    cl_mem bb = upload(ctx, colbin, (size_t)ne * 4u), wb = upload(ctx, w, (size_t)ne * B * 16u);
    cl_mem xb = upload(ctx, x, (size_t)nv * B * 16u), yb = NULL;
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, (size_t)nv * B * 16u, NULL, &yb), GB_OK);
    assert_int_equal(gb_cl_transfer_sweep(g, ob, cb, bb, wb, xb, nv, B, yb), GB_OK);
    assert_int_equal(gb_cl_buffer_read(ctx, yb, (size_t)nv * B * 16u, y), GB_OK);
    gb_cl_buffer_release(ctx, &yb);
    gb_cl_buffer_release(ctx, &xb);
    gb_cl_buffer_release(ctx, &wb);
    gb_cl_buffer_release(ctx, &bb);
    gb_cl_buffer_release(ctx, &cb);
    gb_cl_buffer_release(ctx, &ob);
    gb_cl_graph_destroy(g);
}

static void test_transfer_sweep_matches_host(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    const uint32_t nv = gb_cl_fixture_simulated(ctx) ? 401 : 2001, B = 3, deg_max = 9; /* fewer on Oclgrind */
    uint32_t *offs = gb_malloc_array(nv + 1u, 4);
    assert_non_null(offs);
    offs[0] = 0;
    for (uint32_t v = 0; v < nv; v++)
        offs[v + 1] = offs[v] + (v % 97u == 0 ? 0u : (uint32_t)(gb_mix64(v) % deg_max)); /* some empty rows */
    uint32_t ne = offs[nv];
    uint32_t *col = gb_malloc_array(ne, 4), *colbin = gb_malloc_array(ne, 4);
    float *w = gb_malloc_array((size_t)ne * B * 4u, 4), *x = gb_malloc_array((size_t)nv * B * 4u, 4);
    float *ref = gb_malloc_array((size_t)nv * B * 4u, 4), *y = gb_malloc_array((size_t)nv * B * 4u, 4);
    float *y2 = gb_malloc_array((size_t)nv * B * 4u, 4);
    assert_non_null(y2);
    for (uint32_t k = 0; k < ne; k++) {
        uint64_t r = gb_mix64(k + 1000u);
        col[k] = (uint32_t)(r % nv);
        colbin[k] = (uint32_t)((r >> 32) % B);
    }
    for (size_t i = 0; i < (size_t)ne * B * 4u; i++)
        w[i] = (float)(gb_mix64(i + 7u) >> 40) * 0x1p-24f;
    for (size_t i = 0; i < (size_t)nv * B * 4u; i++)
        x[i] = (float)(gb_mix64(i + 9u) >> 40) * 0x1p-22f;
    gb_ref_transfer(offs, col, colbin, w, x, nv, B, ref);
    run_transfer(ctx, 64, offs, col, colbin, w, x, nv, B, ne, y);
    /* Terms are positive and at most deg_max: with FMA contraction each sum differs from the
     * reference by a few ulp of the result, so 1e-5 relative bounds it with a wide margin. */
    for (size_t i = 0; i < (size_t)nv * B * 4u; i++)
        assert_true(fabsf(y[i] - ref[i]) <= 1e-5f * fabsf(ref[i]) + 1e-30f);
    run_transfer(ctx, 8, offs, col, colbin, w, x, nv, B, ne, y2);
    assert_memory_equal(y, y2, (size_t)nv * B * 16u);
    run_transfer(ctx, 256, offs, col, colbin, w, x, nv, B, ne, y2);
    assert_memory_equal(y, y2, (size_t)nv * B * 16u);
    gb_free(offs);
    gb_free(col);
    gb_free(colbin);
    gb_free(w);
    gb_free(x);
    gb_free(ref);
    gb_free(y);
    gb_free(y2);
}

static void test_csr_permute_reorders(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    const uint32_t n = 1001;
    uint32_t items[1001], in[1001 * 4], out[1001 * 4];
    for (uint32_t i = 0; i < n; i++)
        items[i] = (i * 577u) % n;
    for (uint32_t i = 0; i < n * 4u; i++)
        in[i] = i * 3u + 1u;
    gb_cl_graph *g = NULL;
    assert_int_equal(gb_cl_graph_create(ctx, 64, NULL, &g), GB_OK);
    cl_mem ib = upload(ctx, items, sizeof items), vb = upload(ctx, in, sizeof in), ob = NULL;
    assert_int_equal(gb_cl_buffer_create(ctx, CL_MEM_READ_WRITE, sizeof out, NULL, &ob), GB_OK);
    assert_int_equal(gb_cl_csr_permute(g, vb, ib, n, 4, ob), GB_OK);
    assert_int_equal(gb_cl_buffer_read(ctx, ob, sizeof out, out), GB_OK);
    for (uint32_t k = 0; k < n; k++)
        for (uint32_t c = 0; c < 4; c++)
            assert_int_equal(out[k * 4 + c], in[items[k] * 4 + c]);
    gb_cl_buffer_release(ctx, &ob);
    gb_cl_buffer_release(ctx, &vb);
    gb_cl_buffer_release(ctx, &ib);
    gb_cl_graph_destroy(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scan_matches_host),
        cmocka_unit_test(test_csr_build_matches_host),
        cmocka_unit_test(test_csr_build_rejects_bad_segment),
        cmocka_unit_test(test_segmented_sum_bit_identical_to_host),
        cmocka_unit_test(test_transfer_sweep_matches_host),
        cmocka_unit_test(test_csr_permute_reorders),
    };
    return cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
}
