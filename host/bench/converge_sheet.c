/* SPDX-License-Identifier: MIT */
/* gbgi bench converge, the contact sheet: per scene a row of reference, pt and gbgi at about
 * equal time and their error maps. */
#include <math.h>
#include <string.h>

#include "bench/converge_internal.h"
#include "core/alloc.h"

static void tonemap(const float *src, float *dst, size_t npx, double k)
{
    for (size_t i = 0; i < 3 * npx; i++) {
        double v = fmax(0.0, src[i] * k);
        dst[i] = (float)(v / (1.0 + v) * 1.6 > 1.0 ? 1.0 : v / (1.0 + v) * 1.6);
    }
}

static void errmap(const float *a, const float *ref, float *dst, size_t npx)
{
    for (size_t i = 0; i < npx; i++) {
        double e = 0;
        for (int c = 0; c < 3; c++) {
            double d = a[3 * i + c] - ref[3 * i + c];
            e += d * d / (ref[3 * i + c] * ref[3 * i + c] + 0.01);
        }
        /* sqrt(relSE) of 1 (100% error) is white, 0.33 red. */
        double v = sqrt(e / 3.0);
        v = v > 1.0 ? 1.0 : v;
        dst[3 * i + 0] = (float)fmin(1.0, 3.0 * v);
        dst[3 * i + 1] = (float)fmin(1.0, fmax(0.0, 3.0 * v - 1.0));
        dst[3 * i + 2] = (float)fmin(1.0, fmax(0.0, 3.0 * v - 2.0));
    }
}

#define SHEET_TILES 5

/* One row of the contact sheet (reference, pt, gbgi, pt error, gbgi error) as a new float image
 * of (5 w + 4 gap) × h (times the zoom of small renders). NULL when the result lacks an equal-time pair or memory. */
float *gb_converge_sheet_row(const bench_result *r, const float *ref, int *row_w, int *row_h)
{
    if (r->eq_gb < 0 || r->eq_pt < 0 || !r->gb[r->eq_gb].img0 || !r->pt[r->eq_pt].img0)
        return NULL;
    int w = r->width, h = r->height;
    size_t npx = (size_t)w * h;
    /* Small renders are magnified (nearest neighbour) to at least 128 pixels a side. */
    int zoom = w < 128 && h < 128 ? (128 + (w > h ? w : h) - 1) / (w > h ? w : h) : 1;
    int W = SHEET_TILES * w * zoom + (SHEET_TILES - 1) * SHEET_GAP, H = h * zoom;
    float *row = gb_calloc((size_t)W * H * 3, sizeof(float));
    float *tile = gb_malloc_array(npx * 3, sizeof(float));
    if (!row || !tile) {
        gb_free(row);
        gb_free(tile);
        return NULL;
    }
    for (size_t i = 0; i < (size_t)W * H * 3; i++)
        row[i] = 1.0f;
    double mean = 0;
    for (size_t i = 0; i < 3 * npx; i++)
        mean += isfinite(ref[i]) ? ref[i] : 0.0;
    mean /= 3.0 * (double)npx;
    double k = mean > 0 ? 0.5 / mean : 1.0;
    for (int t = 0; t < SHEET_TILES; t++) {
        const float *pt = r->pt[r->eq_pt].img0, *gb = r->gb[r->eq_gb].img0;
        switch (t) {
        case 0: tonemap(ref, tile, npx, k); break;
        case 1: tonemap(pt, tile, npx, k); break;
        case 2: tonemap(gb, tile, npx, k); break;
        case 3: errmap(pt, ref, tile, npx); break;
        default: errmap(gb, ref, tile, npx); break;
        }
        for (int y = 0; y < H; y++)
            for (int x = 0; x < w * zoom; x++)
                memcpy(row + 3 * ((size_t)y * W + (size_t)t * (w * zoom + SHEET_GAP) + (size_t)x),
                       tile + 3 * ((size_t)(y / zoom) * w + (size_t)(x / zoom)), 3 * sizeof(float));
    }
    gb_free(tile);
    *row_w = W;
    *row_h = H;
    return row;
}
