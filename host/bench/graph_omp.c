/* SPDX-License-Identifier: MIT */
#include "bench/graph_omp.h"

#include <omp.h>
#include <string.h>

#include "common/hash.h"
#include "core/alloc.h"

int gb_omp_hash_insert(uint64_t *table, uint32_t mask, const uint64_t *keys, uint32_t n, uint32_t *rec_slot)
{
    int full = 0;
#pragma omp parallel for schedule(static) reduction(| : full)
    for (uint32_t i = 0; i < n; i++) {
        uint64_t key = keys[i];
        uint32_t slot = GB_ID_NONE;
        if (key != GB_KEY_EMPTY) {
            uint32_t s = gb_hash_slot(key, mask);
            for (uint32_t probe = 0; probe <= mask; probe++) {
                uint64_t cur = __atomic_load_n(&table[s], __ATOMIC_RELAXED);
                if (cur == key) {
                    slot = s;
                    break;
                }
                if (cur == GB_KEY_EMPTY) {
                    uint64_t expected = GB_KEY_EMPTY;
                    if (__atomic_compare_exchange_n(&table[s], &expected, key, 0, __ATOMIC_RELAXED, __ATOMIC_RELAXED) ||
                        expected == key) {
                        slot = s;
                        break;
                    }
                }
                s = (s + 1u) & mask;
            }
            if (slot == GB_ID_NONE)
                full = 1;
        }
        rec_slot[i] = slot;
    }
    return full ? -1 : 0;
}

void gb_omp_hash_lookup(const uint64_t *table, uint32_t mask, const uint32_t *slot_ids, const uint64_t *keys,
                        uint32_t n, uint32_t *ids)
{
#pragma omp parallel for schedule(static)
    for (uint32_t i = 0; i < n; i++) {
        uint64_t key = keys[i];
        uint32_t id = GB_ID_NONE;
        if (key != GB_KEY_EMPTY) {
            uint32_t s = gb_hash_slot(key, mask);
            for (uint32_t probe = 0; probe <= mask; probe++) {
                if (table[s] == key) {
                    id = slot_ids[s];
                    break;
                }
                if (table[s] == GB_KEY_EMPTY)
                    break;
                s = (s + 1u) & mask;
            }
        }
        ids[i] = id;
    }
}

uint32_t gb_omp_hash_compact(const uint64_t *table, uint32_t mask, uint32_t *rank, uint32_t *slot_ids,
                             uint64_t *dense_keys)
{
    uint32_t cap = mask + 1u, chunks = gb_hash_chunks(cap);
#pragma omp parallel for schedule(static)
    for (uint32_t t = 0; t < chunks; t++)
        rank[t] = gb_hash_chunk_count(table, mask, t);
    uint32_t count = gb_omp_scan(rank, rank, chunks);
    if (count == cap)
        return count;
    uint32_t spill = gb_hash_wrap_spill(table, mask);
#pragma omp parallel for schedule(static)
    for (uint32_t t = 0; t < chunks; t++)
        gb_hash_chunk_assign(table, mask, t, rank[t], count, spill, slot_ids, dense_keys);
    return count;
}

void gb_omp_hash_ids(const uint32_t *rec_slot, const uint32_t *slot_ids, uint32_t n, uint32_t *ids)
{
#pragma omp parallel for schedule(static)
    for (uint32_t i = 0; i < n; i++)
        ids[i] = rec_slot[i] == GB_ID_NONE ? GB_ID_NONE : slot_ids[rec_slot[i]];
}

void gb_omp_edge_keys(const uint32_t *src, const uint32_t *dst, uint32_t n, uint64_t *keys)
{
#pragma omp parallel for schedule(static)
    for (uint32_t i = 0; i < n; i++)
        keys[i] = (src[i] == GB_ID_NONE || dst[i] == GB_ID_NONE) ? GB_KEY_EMPTY : gb_edge_key_pack(src[i], dst[i]);
}

uint32_t gb_omp_scan(const uint32_t *in, uint32_t *out, uint32_t n)
{
    enum { MAX_T = 256 };
    uint32_t part[MAX_T + 1] = {0};
    int nt = omp_get_max_threads();
    if (nt > MAX_T)
        nt = MAX_T;
#pragma omp parallel num_threads(nt)
    {
        int t = omp_get_thread_num(), T = omp_get_num_threads();
        uint32_t b = (uint32_t)((uint64_t)n * t / T), e = (uint32_t)((uint64_t)n * (t + 1) / T);
        uint32_t s = 0;
        for (uint32_t i = b; i < e; i++)
            s += in[i];
        part[t + 1] = s;
#pragma omp barrier
#pragma omp single
        for (int k = 0; k < T; k++)
            part[k + 1] += part[k];
        s = part[t];
        for (uint32_t i = b; i < e; i++) {
            uint32_t v = in[i];
            out[i] = s;
            s += v;
        }
    }
    uint32_t total = 0;
    for (int k = 0; k < nt; k++)
        total = part[k + 1] > total ? part[k + 1] : total;
    return total;
}

static void sort_segment(uint32_t *a, uint32_t m)
{
    /* Shell sort: segments are short (a few records per voxel); longer ones are rare in the
     * benchmark's data, and the gaps keep them fast enough. (The device builds its CSR by a
     * bucket partition and per-bucket counting sort instead, graph/csr.cl; this is the counting
     * sort a plain C version would use.) */
    static const uint32_t gaps[] = {701, 301, 132, 57, 23, 10, 4, 1};
    for (int gi = 0; gi < 8; gi++) {
        uint32_t gap = gaps[gi];
        for (uint32_t i = gap; i < m; i++) {
            uint32_t v = a[i], j = i;
            while (j >= gap && a[j - gap] > v) {
                a[j] = a[j - gap];
                j -= gap;
            }
            a[j] = v;
        }
    }
}

uint32_t gb_omp_csr_build(const uint32_t *seg, uint32_t n, uint32_t num_segments, uint32_t *offsets, uint32_t *fill,
                          uint32_t *items)
{
    memset(offsets, 0, ((size_t)num_segments + 1u) * 4u);
    memset(fill, 0, (size_t)num_segments * 4u);
#pragma omp parallel for schedule(static)
    for (uint32_t i = 0; i < n; i++)
        if (seg[i] < num_segments)
            __atomic_fetch_add(&offsets[seg[i]], 1u, __ATOMIC_RELAXED);
    uint32_t total = gb_omp_scan(offsets, offsets, num_segments + 1u);
#pragma omp parallel for schedule(static)
    for (uint32_t i = 0; i < n; i++) {
        uint32_t s = seg[i];
        if (s < num_segments)
            items[offsets[s] + __atomic_fetch_add(&fill[s], 1u, __ATOMIC_RELAXED)] = i;
    }
#pragma omp parallel for schedule(dynamic, 1024)
    for (uint32_t s = 0; s < num_segments; s++)
        sort_segment(items + offsets[s], offsets[s + 1] - offsets[s]);
    return total;
}

void gb_omp_segmented_sum(const uint32_t *offsets, const uint32_t *items, uint32_t num_segments, const float *values,
                          uint32_t channels, float *out)
{
#pragma omp parallel for schedule(static)
    for (uint32_t s = 0; s < num_segments; s++)
        for (uint32_t c = 0; c < channels; c++) {
            float acc = 0.0f;
            for (uint32_t k = offsets[s]; k < offsets[s + 1]; k++)
                acc += values[(size_t)items[k] * channels + c];
            out[(size_t)s * channels + c] = acc;
        }
}

void gb_omp_transfer_sweep(const uint32_t *offsets, const uint32_t *col, const uint32_t *colbin, const float *w,
                           const float *x, uint32_t num_voxels, uint32_t bins, float *y)
{
#pragma omp parallel for schedule(static)
    for (uint32_t v = 0; v < num_voxels; v++)
        for (uint32_t b = 0; b < bins; b++) {
            float acc[4] = {0.0f, 0.0f, 0.0f, 0.0f};
            for (uint32_t k = offsets[v]; k < offsets[v + 1]; k++) {
                const float *wk = w + 4 * ((size_t)k * bins + b);
                const float *xu = x + 4 * ((size_t)col[k] * bins + colbin[k]);
                for (int c = 0; c < 4; c++)
                    acc[c] += wk[c] * xu[c];
            }
            memcpy(y + 4 * ((size_t)v * bins + b), acc, sizeof acc);
        }
}
