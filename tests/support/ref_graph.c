/* SPDX-License-Identifier: MIT */
#include "support/ref_graph.h"

#include <stdlib.h>
#include <string.h>

#include "common/hash.h"
#include "core/alloc.h"

/* Orders keys by fmix64, the order of the device's dense ids. */
static int cmp_fmix(const void *a, const void *b)
{
    uint64_t x = gb_hash_fmix64(*(const uint64_t *)a), y = gb_hash_fmix64(*(const uint64_t *)b);
    return (x > y) - (x < y);
}

gb_status gb_ref_unique(const uint64_t *keys, uint32_t n, uint32_t capacity, uint32_t *ids, uint64_t *dense_keys,
                        uint32_t *count)
{
    gb_status st = GB_OK;
    const uint32_t mask = capacity - 1u;
    uint64_t *tk = gb_malloc_array(capacity, sizeof *tk);
    uint32_t *tid = gb_malloc_array(capacity, sizeof *tid);
    *count = 0;
    if (!tk || !tid) {
        st = GB_NOMEM;
        goto done;
    }
    /* Serial linear probing at the device's capacity, for its full status only: the ids are
     * the distinct keys sorted by fmix64, computed without the table's clusters, so that this
     * checks the device's slot-wise ranking rather than repeating it. */
    memset(tk, 0xff, (size_t)capacity * sizeof *tk);
    uint32_t m = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint64_t k = keys[i];
        if (k == GB_KEY_EMPTY)
            continue;
        uint32_t s = gb_hash_slot(k, mask), probe = 0;
        while (tk[s] != GB_KEY_EMPTY && tk[s] != k && probe++ < mask)
            s = (s + 1u) & mask;
        if (tk[s] != k && tk[s] != GB_KEY_EMPTY) {
            st = GB_TABLE_FULL;
            goto done;
        }
        if (tk[s] == GB_KEY_EMPTY) {
            tk[s] = k;
            dense_keys[m++] = k;
        }
    }
    if (m == capacity) {
        st = GB_TABLE_FULL;
        goto done;
    }
    qsort(dense_keys, m, sizeof *dense_keys, cmp_fmix);
    *count = m;
    /* The records' ids by key: each dense key's slot gets its id. */
    for (uint32_t id = 0; id < m; id++) {
        uint32_t s = gb_hash_slot(dense_keys[id], mask);
        while (tk[s] != dense_keys[id])
            s = (s + 1u) & mask;
        tid[s] = id;
    }
    for (uint32_t i = 0; i < n; i++) {
        uint64_t k = keys[i];
        ids[i] = GB_ID_NONE;
        if (k == GB_KEY_EMPTY)
            continue;
        uint32_t s = gb_hash_slot(k, mask);
        while (tk[s] != k)
            s = (s + 1u) & mask;
        ids[i] = tid[s];
    }
done:
    gb_free(tk);
    gb_free(tid);
    return st;
}

uint32_t gb_ref_scan(const uint32_t *in, uint32_t *out, uint32_t n)
{
    uint32_t s = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t v = in[i];
        out[i] = s;
        s += v;
    }
    return s;
}

uint32_t gb_ref_csr(const uint32_t *seg, uint32_t n, uint32_t num_segments, uint32_t *offsets, uint32_t *items)
{
    memset(offsets, 0, ((size_t)num_segments + 1u) * sizeof *offsets);
    for (uint32_t i = 0; i < n; i++)
        if (seg[i] < num_segments)
            offsets[seg[i] + 1u]++;
    for (uint32_t s = 0; s < num_segments; s++)
        offsets[s + 1u] += offsets[s];
    uint32_t *fill = gb_calloc(num_segments ? num_segments : 1u, sizeof *fill);
    if (!fill)
        return 0;
    for (uint32_t i = 0; i < n; i++)
        if (seg[i] < num_segments)
            items[offsets[seg[i]] + fill[seg[i]]++] = i;
    gb_free(fill);
    return offsets[num_segments];
}

void gb_ref_segmented_sum(const uint32_t *offsets, const uint32_t *items, uint32_t num_segments, const float *values,
                          uint32_t channels, float *out)
{
    for (uint32_t s = 0; s < num_segments; s++)
        for (uint32_t c = 0; c < channels; c++) {
            float acc = 0.0f;
            for (uint32_t k = offsets[s]; k < offsets[s + 1u]; k++)
                acc += values[(size_t)items[k] * channels + c];
            out[(size_t)s * channels + c] = acc;
        }
}

void gb_ref_transfer(const uint32_t *offsets, const uint32_t *col, const uint32_t *colbin, const float *w,
                     const float *x, uint32_t num_voxels, uint32_t bins, float *y)
{
    for (uint32_t v = 0; v < num_voxels; v++)
        for (uint32_t b = 0; b < bins; b++) {
            float acc[4] = {0.0f, 0.0f, 0.0f, 0.0f};
            for (uint32_t k = offsets[v]; k < offsets[v + 1u]; k++) {
                const float *wk = w + 4 * ((size_t)k * bins + b);
                const float *xu = x + 4 * ((size_t)col[k] * bins + colbin[k]);
                for (int c = 0; c < 4; c++)
                    acc[c] += wk[c] * xu[c];
            }
            memcpy(y + 4 * ((size_t)v * bins + b), acc, sizeof acc);
        }
}
