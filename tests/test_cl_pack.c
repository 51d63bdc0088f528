/* SPDX-License-Identifier: MIT */
/* Voxel and edge key packing (kernels/common/pack.h, DESIGN §4) and the slot hash, on the host. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <setjmp.h>
#include <cmocka.h>

#include "common/hash.h"
#include "common/pack.h"
#include "common/rng.h"
#include "gbgi/keys.h"
#include "gbgi/params.h"
#include "gbgi/refine.h"

static void test_voxel_key_round_trips_at_limits(void **state)
{
    (void)state;
    const int32_t coords[] = {GB_PACK_COORD_MIN, -1, 0, 1, GB_PACK_COORD_MAX};
    const uint32_t levels[] = {0, 7, GB_PACK_LEVEL_MAX}, buckets[] = {0, 23, GB_PACK_BUCKET_MAX},
                   mats[] = {0, 511, GB_PACK_MATERIAL_MAX};
    for (int a = 0; a < 5; a++)
        for (int b = 0; b < 5; b++)
            for (int c = 0; c < 5; c++)
                for (int l = 0; l < 3; l++)
                    for (int n = 0; n < 3; n++)
                        for (int m = 0; m < 3; m++) {
                            uint64_t k = gb_voxel_key_pack(coords[a], coords[b], coords[c], levels[l], buckets[n], mats[m]);
                            assert_true(k != GB_KEY_EMPTY);
                            assert_int_equal(gb_voxel_key_ix(k), coords[a]);
                            assert_int_equal(gb_voxel_key_iy(k), coords[b]);
                            assert_int_equal(gb_voxel_key_iz(k), coords[c]);
                            assert_int_equal(gb_voxel_key_level(k), levels[l]);
                            assert_int_equal(gb_voxel_key_bucket(k), buckets[n]);
                            assert_int_equal(gb_voxel_key_material(k), mats[m]);
                        }
    /* The largest key in every field is still not the sentinel. */
    assert_true(gb_voxel_key_pack(GB_PACK_COORD_MAX, GB_PACK_COORD_MAX, GB_PACK_COORD_MAX, GB_PACK_LEVEL_MAX,
                                  GB_PACK_BUCKET_MAX, GB_PACK_MATERIAL_MAX) != GB_KEY_EMPTY);
}

static void test_voxel_key_refuses_out_of_range_fields(void **state)
{
    (void)state;
    assert_false(gb_voxel_key_in_range(GB_PACK_COORD_MAX + 1, 0, 0, 0, 0, 0));
    assert_false(gb_voxel_key_in_range(0, GB_PACK_COORD_MIN - 1, 0, 0, 0, 0));
    assert_false(gb_voxel_key_in_range(0, 0, 1 << 20, 0, 0, 0));
    assert_false(gb_voxel_key_in_range(0, 0, 0, GB_PACK_LEVEL_MAX + 1, 0, 0));
    assert_false(gb_voxel_key_in_range(0, 0, 0, 0, GB_PACK_BUCKET_MAX + 1, 0));
    assert_false(gb_voxel_key_in_range(0, 0, 0, 0, 0, GB_PACK_MATERIAL_MAX + 1));
    assert_true(gb_voxel_key_pack(0, 0, 0, 16, 0, 0) == GB_KEY_EMPTY);
    assert_true(gb_voxel_key_in_range(0, 0, 0, 0, 0, 0));
}

static void test_voxel_keys_differ_in_every_field(void **state)
{
    (void)state;
    uint64_t base = gb_voxel_key_pack(1, 2, 3, 4, 5, 6);
    assert_true(gb_voxel_key_pack(2, 2, 3, 4, 5, 6) != base);
    assert_true(gb_voxel_key_pack(1, 3, 3, 4, 5, 6) != base);
    assert_true(gb_voxel_key_pack(1, 2, 4, 4, 5, 6) != base);
    assert_true(gb_voxel_key_pack(1, 2, 3, 5, 5, 6) != base);
    assert_true(gb_voxel_key_pack(1, 2, 3, 4, 6, 6) != base);
    assert_true(gb_voxel_key_pack(1, 2, 3, 4, 5, 7) != base);
}

static void test_edge_key_packs_ids(void **state)
{
    (void)state;
    uint64_t k = gb_edge_key_pack(0xfffffffeu, 0xfffffffeu);
    assert_true(k != GB_KEY_EMPTY); /* dense ids are below GB_ID_NONE */
    assert_int_equal(gb_edge_key_src(k), 0xfffffffeu);
    assert_int_equal(gb_edge_key_dst(gb_edge_key_pack(7, 9)), 9);
    assert_int_equal(gb_edge_key_src(gb_edge_key_pack(7, 9)), 7);
}

static void test_hash_slot_spreads_neighbouring_voxels(void **state)
{
    (void)state;
    /* 4096 neighbouring cells into 8192 slots: a good mix leaves about e^-0.5 ≈ 61% of slots
     * empty; a bad one (low bits only) would cluster. 55..67% is several sigma wide. */
    static unsigned char used[8192];
    int filled = 0;
    for (int x = 0; x < 16; x++)
        for (int y = 0; y < 16; y++)
            for (int z = 0; z < 16; z++) {
                uint32_t s = gb_hash_slot(gb_voxel_key_pack(x, y, z, 0, 0, 0), 8191u);
                filled += !used[s];
                used[s] = 1;
            }
    double empty = 1.0 - filled / 8192.0;
    assert_true(empty > 0.55 && empty < 0.67);
}

/* The tent filter's corners (gb_gbgi_tent_corners): for random points of a jittered grid, the 8
 * keys are the 2×2×2 cells around the point at its own level, normal bucket and material, the
 * point's own voxel is one of them, the weights are in [0, 1] and sum to 1, and they reproduce
 * a linear function of the cell centres at the point exactly (the box filter is off by up to
 * half a cell's slope there). */
static void test_tent_corners_interpolate_linear_fields(void **state)
{
    (void)state;
    gb_gbgi_params p = {0};
    p.h0 = 1.0f / 1048576.0f;
    p.level_scale = 0.004f;
    p.cam[0] = 0.1f;
    p.cam[1] = -0.2f;
    p.cam[2] = 0.3f;
    gb_rng rng = gb_rng_init(77, 0, 0);
    for (int k = 0; k < 3; k++)
        p.jitter[k] = gb_rng_float(&rng);
    gb_vec3 n = gb_v3(0.0f, 0.0f, 1.0f);
    for (int t = 0; t < 20000; t++) {
        gb_vec3 pos = gb_v3(4.0f * gb_rng_float(&rng) - 2.0f, 4.0f * gb_rng_float(&rng) - 2.0f,
                            4.0f * gb_rng_float(&rng) - 2.0f);
        gb_u64 keys[8];
        float w[8];
        assert_true(gb_gbgi_tent_corners(&p, pos, n, 5, keys, w));
        gb_u32 level = 0;
        float c[3] = {0.0f, 0.0f, 0.0f};
        assert_true(gb_gbgi_voxel_cell(&p, pos, 0u, &level, &c[0], &c[1], &c[2]));
        gb_u64 own = gb_gbgi_voxel_key(&p, pos, n, 5);
        int found = 0;
        double wsum = 0.0, f = 0.0;
        for (int k = 0; k < 8; k++) {
            assert_true(w[k] >= 0.0f && w[k] <= 1.0f);
            assert_int_equal(gb_voxel_key_level(keys[k]), level);
            assert_int_equal(gb_voxel_key_material(keys[k]), 5);
            assert_int_equal(gb_voxel_key_bucket(keys[k]), gb_normal_bucket(n));
            found += keys[k] == own;
            wsum += w[k];
            /* f(cell centre) = 0.3·x − 1.7·y + 2.2·z + 1 */
            f += w[k] * (0.3 * (gb_voxel_key_ix(keys[k]) + 0.5) - 1.7 * (gb_voxel_key_iy(keys[k]) + 0.5) +
                         2.2 * (gb_voxel_key_iz(keys[k]) + 0.5) + 1.0);
        }
        assert_int_equal(found, 1);
        assert_true(fabs(wsum - 1.0) < 1e-5);
        double exact = 0.3 * c[0] - 1.7 * c[1] + 2.2 * c[2] + 1.0;
        if (fabs(f - exact) > 1e-3 * (1.0 + fabs(exact)))
            fail_msg("point %d: tent %.6f, linear field %.6f", t, f, exact);
    }
}

/* The refinement test (gb_gbgi_refine_test): over 20000 voxels of 100 records whose octants
 * share one lit probability (0.3) it splits about 0.01 of them (its level, 200 expected, binomial
 * sd 14; 130..270 allowed, so that a wrong quantile table fails), while
 * voxels of 128 records lit on one side (four octants at 0.9, four at 0.1) split nearly always
 * (≥ 99%); too few records, all lit or none lit never split. */
static void test_refine_test_level_and_power(void **state)
{
    (void)state;
    gb_rng rng = gb_rng_init(91, 0, 0);
    int false_splits = 0, true_splits = 0;
    for (int t = 0; t < 20000; t++) {
        gb_u32 c[8] = {0}, l[8] = {0};
        for (int r = 0; r < 100; r++) {
            int k = (int)(gb_rng_float(&rng) * 8.0f);
            c[k]++;
            l[k] += gb_rng_float(&rng) < 0.3f;
        }
        false_splits += gb_gbgi_refine_test(c, l);
    }
    for (int t = 0; t < 2000; t++) {
        gb_u32 c[8] = {0}, l[8] = {0};
        for (int r = 0; r < 128; r++) {
            int k = (int)(gb_rng_float(&rng) * 8.0f);
            c[k]++;
            l[k] += gb_rng_float(&rng) < (k < 4 ? 0.9f : 0.1f);
        }
        true_splits += gb_gbgi_refine_test(c, l);
    }
    printf("refine test: %d of 20000 homogeneous voxels split, %d of 2000 half-lit ones\n", false_splits, true_splits);
    assert_true(false_splits >= 130 && false_splits <= 270);
    assert_true(true_splits >= 1980);
    gb_u32 few[8] = {3, 3, 3, 3, 0, 0, 0, 0}, few_lit[8] = {3, 3, 0, 0, 0, 0, 0, 0};
    assert_false(gb_gbgi_refine_test(few, few_lit)); /* 12 records: below GB_GBGI_REFINE_MIN */
    gb_u32 all[8] = {40, 40, 40, 40, 40, 40, 40, 40}, all_lit[8] = {40, 40, 40, 40, 40, 40, 40, 40},
           none[8] = {0};
    assert_false(gb_gbgi_refine_test(all, all_lit));
    gb_u32 all2[8] = {40, 40, 40, 40, 40, 40, 40, 40};
    assert_false(gb_gbgi_refine_test(all2, none));
    /* Huge voxels (counts scaled down by the shift) still decide: a clean step splits. */
    gb_u32 big[8] = {1u << 22, 1u << 22, 1u << 22, 1u << 22, 1u << 22, 1u << 22, 1u << 22, 1u << 22},
           big_lit[8] = {1u << 22, 1u << 22, 1u << 22, 1u << 22, 0, 0, 0, 0};
    assert_true(gb_gbgi_refine_test(big, big_lit));
}

/* gb_gbgi_refine_voxel: a voxel whose records are all lit through their continuations but
 * directly lit on one side only (light through gaps) splits on the direct counts; one whose
 * continuations find an occluder nearby on one side only (gb_gbgi_record_near) splits on those;
 * one that agrees on all three does not; the caller's arrays are left as they were. */
static void test_refine_voxel_tests_direct_light_too(void **state)
{
    (void)state;
    const gb_u32 cnt[8] = {0, 0, 0, 0, 60, 60, 60, 60}, lit[8] = {0, 0, 0, 0, 60, 60, 60, 60},
                 direct[8] = {0, 0, 0, 0, 30, 0, 30, 0}, even[8] = {0, 0, 0, 0, 15, 15, 15, 15};
    gb_u32 c[8], l[8], d[8];
    memcpy(c, cnt, sizeof c);
    memcpy(l, lit, sizeof l);
    memcpy(d, direct, sizeof d);
    const gb_u32 none[8] = {0};
    assert_true(gb_gbgi_refine_voxel(c, l, d, none));
    assert_memory_equal(c, cnt, sizeof c);
    assert_memory_equal(l, lit, sizeof l);
    assert_memory_equal(d, direct, sizeof d);
    assert_false(gb_gbgi_refine_voxel(c, l, even, none));
    assert_true(gb_gbgi_refine_voxel(c, l, even, direct));
    assert_false(gb_gbgi_refine_voxel(c, l, even, even));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_voxel_key_round_trips_at_limits),
        cmocka_unit_test(test_voxel_key_refuses_out_of_range_fields),
        cmocka_unit_test(test_voxel_keys_differ_in_every_field),
        cmocka_unit_test(test_edge_key_packs_ids),
        cmocka_unit_test(test_hash_slot_spreads_neighbouring_voxels),
        cmocka_unit_test(test_tent_corners_interpolate_linear_fields),
        cmocka_unit_test(test_refine_test_level_and_power),
        cmocka_unit_test(test_refine_voxel_tests_direct_light_too),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
