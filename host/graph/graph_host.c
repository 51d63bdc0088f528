/* SPDX-License-Identifier: MIT */
/* Host reference of the graph stages (DESIGN §4–§6): voxels, edges, weights, depth-sliced
 * transfer and primary gather, serial and deterministic. The OpenCL stages are checked against
 * it, and it runs the integrator where no device is wanted. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/hash.h"
#include "common/pack.h"
#include "common/rng.h"
#include "common/sampling.h"
#include "core/alloc.h"
#include "core/log.h"
#include "gbgi/bins.h"
#include "gbgi/cover.h"
#include "gbgi/irradiance.h"
#include "gbgi/keys.h"
#include "gbgi/lobes.h"
#include "gbgi/neighbours.h"
#include "gbgi/params.h"
#include "gbgi/records.h"
#include "gbgi/refine.h"
#include "graph/gbgi.h"

void gb_graph_free(gb_graph *g)
{
    gb_free(g->rec_voxel);
    gb_free(g->rec_node);
    gb_free(g->vox_count);
    gb_free(g->vox_key);
    gb_free(g->vox_rec_off);
    gb_free(g->vox_recs);
    gb_free(g->vox_mat);
    gb_free(g->vox_n);
    gb_free(g->vox_o);
    gb_free(g->vox_alb);
    gb_free(g->vox_k);
    gb_free(g->node_off);
    gb_free(g->edge_off);
    gb_free(g->edge_dst);
    gb_free(g->w_off);
    gb_free(g->w);
    gb_free(g->d);
    gb_free(g->l);
    memset(g, 0, sizeof *g);
}

static uint32_t hash_slot(uint64_t k, uint32_t mask) { return (uint32_t)gb_mix64(k) & mask; }

/* Orders keys by fmix64, the order of the device's dense ids. */
static int cmp_fmix(const void *a, const void *b)
{
    uint64_t x = gb_hash_fmix64(*(const uint64_t *)a), y = gb_hash_fmix64(*(const uint64_t *)b);
    return (x > y) - (x < y);
}

/* Dense ids for keys: open addressing with linear probing, then the distinct keys in order of
 * gb_hash_fmix64, the device's canonical order (gb_cl_hash_compact), so that the two graphs
 * number voxels and edges alike and sum in the same orders; like the device's, the ids depend
 * on the set of keys only. ids[i] receives the id of keys[i]. */
static gb_status dense_ids(const uint64_t *keys, uint32_t n, uint32_t *ids, uint32_t *num_ids, uint64_t **uniq)
{
    uint32_t cap = 16;
    while (cap < 2 * (uint64_t)n + 16)
        cap *= 2;
    uint64_t *table = gb_malloc_array(cap, sizeof(uint64_t));
    uint32_t *slot_id = gb_malloc_array(cap, sizeof(uint32_t));
    uint32_t *rec_slot = gb_malloc_array(n ? n : 1, sizeof(uint32_t));
    uint64_t *sorted = gb_malloc_array(n ? n : 1, sizeof(uint64_t));
    gb_status st = GB_OK;
    if (!table || !slot_id || !rec_slot || !sorted) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for a hash table of %u slots", cap);
        goto done;
    }
    for (uint32_t i = 0; i < cap; i++)
        table[i] = GB_KEY_EMPTY;
    uint32_t m = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t s = hash_slot(keys[i], cap - 1);
        while (table[s] != GB_KEY_EMPTY && table[s] != keys[i])
            s = (s + 1) & (cap - 1);
        if (table[s] == GB_KEY_EMPTY)
            sorted[m++] = keys[i];
        table[s] = keys[i];
        rec_slot[i] = s;
    }
    qsort(sorted, m, sizeof *sorted, cmp_fmix);
    for (uint32_t id = 0; id < m; id++) {
        uint32_t s = hash_slot(sorted[id], cap - 1);
        while (table[s] != sorted[id])
            s = (s + 1) & (cap - 1);
        slot_id[s] = id;
    }
    for (uint32_t i = 0; i < n; i++)
        ids[i] = slot_id[rec_slot[i]];
    *num_ids = m;
    if (uniq) {
        *uniq = gb_malloc_array(m ? m : 1, sizeof(uint64_t));
        if (!*uniq) {
            st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for %u keys", m);
            goto done;
        }
        memcpy(*uniq, sorted, (size_t)m * sizeof(uint64_t));
    }
done:
    gb_free(table);
    gb_free(slot_id);
    gb_free(rec_slot);
    gb_free(sorted);
    return st;
}

static gb_vec3 ld3(const float *a, uint32_t i) { return gb_v3(a[3 * i], a[3 * i + 1], a[3 * i + 2]); }

/* Refinement (gb_gbgi_refine_test, as gb_gbgi_refine_count and gb_gbgi_refine_keys): the records
 * of a voxel whose octants disagree about the light get keys grid->refine levels finer (those
 * whose finer key would be out of range keep theirs), then the voxels are numbered again. */
static gb_status refine_voxels(const gb_records *rec, const gb_gbgi_params *grid, uint64_t *keys, gb_graph *gr,
                               uint64_t **vkeys)
{
    uint32_t n = rec->count, nv = gr->num_voxels;
    /* Per voxel and octant: records, lit records, directly lit records (own light sample) and
     * records whose continuation hit a surface nearby (gb_gbgi_record_near). */
    uint32_t *cnt = gb_calloc((size_t)nv * 32 + 32, sizeof(uint32_t));
    if (!cnt)
        return gb_errorf(GB_NOMEM, "gbgi: out of host memory for the refinement test of %u voxels", nv);
    for (uint32_t i = 0; i < n; i++) {
        uint32_t k, v = gr->rec_voxel[i];
        uint64_t key = gb_gbgi_voxel_key_octant(grid, ld3(rec->pos, i), gb_oct_decode(rec->n_oct[i]),
                                                rec->mat[i] & GB_REC_MAT_MASK, 0u, &k);
        uint32_t *c = &cnt[32 * (size_t)v];
        c[k]++;
        if (gb_gbgi_record_lit(rec->ll, rec->mat, i, n))
            c[8 + k]++;
        if (gb_gbgi_record_direct(rec->ll, i))
            c[16 + k]++;
        if (gb_gbgi_record_near(grid, rec->pos, rec->mat, i, n, key))
            c[24 + k]++;
    }
    uint8_t *split = gb_malloc_array(nv ? nv : 1, 1);
    if (!split) {
        gb_free(cnt);
        return gb_errorf(GB_NOMEM, "gbgi: out of host memory for the refinement test of %u voxels", nv);
    }
    uint32_t any = 0;
    for (uint32_t v = 0; v < nv; v++) {
        const uint32_t *c = &cnt[32 * (size_t)v];
        split[v] = (uint8_t)gb_gbgi_refine_voxel(c, c + 8, c + 16, c + 24);
        any += split[v];
    }
    gb_free(cnt);
    gb_status st = GB_OK;
    if (any) {
        for (uint32_t i = 0; i < n; i++) {
            if (!split[gr->rec_voxel[i]])
                continue;
            uint64_t k = gb_gbgi_voxel_key_refined(grid, ld3(rec->pos, i), gb_oct_decode(rec->n_oct[i]),
                                                   rec->mat[i] & GB_REC_MAT_MASK, grid->refine);
            if (k != GB_KEY_EMPTY)
                keys[i] = k;
        }
        gb_free(*vkeys);
        *vkeys = NULL;
        st = dense_ids(keys, n, gr->rec_voxel, &gr->num_voxels, vkeys);
    }
    gb_free(split);
    return st;
}

/* Counting sort of items by group: off (groups+1) and list (items in index order per group). */
static gb_status group_by(const uint32_t *group, uint32_t n, uint32_t groups, uint32_t **off, uint32_t **list)
{
    *off = gb_calloc((size_t)groups + 1, sizeof(uint32_t));
    *list = gb_malloc_array(n ? n : 1, sizeof(uint32_t));
    uint32_t *fill = gb_calloc((size_t)groups + 1, sizeof(uint32_t));
    if (!*off || !*list || !fill) {
        gb_free(fill);
        return gb_errorf(GB_NOMEM, "gbgi: out of host memory grouping %u items", n);
    }
    for (uint32_t i = 0; i < n; i++)
        if (group[i] != GB_ID_NONE)
            (*off)[group[i] + 1]++;
    for (uint32_t g = 0; g < groups; g++)
        (*off)[g + 1] += (*off)[g];
    for (uint32_t i = 0; i < n; i++)
        if (group[i] != GB_ID_NONE)
            (*list)[(*off)[group[i]] + fill[group[i]]++] = i;
    gb_free(fill);
    return GB_OK;
}


/* A voxel's representative BSDF (DESIGN §5): its material with the mean albedo of its records
 * (textures included) as base colour, and its clearcoat factors. */
static gb_bsdf material_bsdf(const gb_material *m, gb_vec3 albedo)
{
    gb_bsdf b = gb_bsdf_make(albedo, m->metallic, m->roughness,
                             gb_v3(m->specular_color[0], m->specular_color[1], m->specular_color[2]), m->specular,
                             m->transmission, m->ior, m->flags);
    gb_bsdf_add_coat(&b, m->clearcoat, m->clearcoat_roughness);
    return b;
}

gb_status gb_graph_build_host(const gb_scene *sc, const gb_records *rec, gb_gbgi_params grid,
                              gb_graph *gr)
{
    memset(gr, 0, sizeof *gr);
    uint32_t n = rec->count;
    gb_status st = GB_OK;
    uint64_t *keys = gb_malloc_array(n ? n : 1, sizeof(uint64_t));
    uint64_t *vkeys = NULL, *ekeys = NULL, *eu = NULL;
    uint32_t *rec_edge = NULL, *edge_src = NULL;
    gr->rec_voxel = gb_malloc_array(n ? n : 1, sizeof(uint32_t));
    gr->rec_node = gb_malloc_array(n ? n : 1, sizeof(uint32_t));
    if (!keys || !gr->rec_voxel || !gr->rec_node) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for %u records", n);
        goto fail;
    }
    /* 1. Voxel keys and dense voxel ids. */
    for (uint32_t i = 0; i < n; i++) {
        keys[i] = gb_gbgi_voxel_key(&grid, gb_v3(rec->pos[3 * i], rec->pos[3 * i + 1], rec->pos[3 * i + 2]),
                                    gb_oct_decode(rec->n_oct[i]), rec->mat[i] & GB_REC_MAT_MASK);
        if (keys[i] == GB_KEY_EMPTY) {
            st = gb_errorf(GB_RANGE,
                           "%s: hit point (%g, %g, %g) is outside the voxel-key range (DESIGN §4: 2^14 cells per "
                           "axis and level, 1024 materials)",
                           sc->path, rec->pos[3 * i], rec->pos[3 * i + 1], rec->pos[3 * i + 2]);
            goto fail;
        }
    }
    if ((st = dense_ids(keys, n, gr->rec_voxel, &gr->num_voxels, &vkeys)))
        goto fail;
    if (grid.refine && (st = refine_voxels(rec, &grid, keys, gr, &vkeys)))
        goto fail;
    uint32_t nv = gr->num_voxels;
    if ((st = group_by(gr->rec_voxel, n, nv, &gr->vox_rec_off, &gr->vox_recs)))
        goto fail;
    gr->vox_count = gb_malloc_array(nv ? nv : 1, sizeof(uint32_t));
    gr->vox_mat = gb_malloc_array(nv ? nv : 1, sizeof(uint32_t));
    gr->vox_n = gb_malloc_array((size_t)(nv ? nv : 1) * 3, sizeof(float));
    gr->vox_o = gb_malloc_array(nv ? nv : 1, sizeof(float));
    gr->vox_alb = gb_malloc_array((size_t)(nv ? nv : 1) * 3, sizeof(float));
    gr->vox_k = gb_malloc_array(nv ? nv : 1, sizeof(uint32_t));
    gr->node_off = gb_malloc_array((size_t)nv + 1, sizeof(uint32_t));
    if (!gr->vox_count || !gr->vox_mat || !gr->vox_n || !gr->vox_o || !gr->vox_alb || !gr->vox_k || !gr->node_off) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for %u voxels", nv);
        goto fail;
    }
    /* 2. Per voxel: count, material, mean normal (summed in record order), bins. */
    gr->node_off[0] = 0;
    for (uint32_t v = 0; v < nv; v++) {
        uint32_t a = gr->vox_rec_off[v], b = gr->vox_rec_off[v + 1];
        gb_vec3 ns = gb_v3s(0.0f), alb = gb_v3s(0.0f);
        for (uint32_t k = a; k < b; k++) {
            ns = gb_vec3_add(ns, gb_oct_decode(rec->n_oct[gr->vox_recs[k]]));
            alb = gb_vec3_add(alb, gb_albedo_unpack(rec->albedo[gr->vox_recs[k]]));
        }
        alb = gb_vec3_scale(alb, 1.0f / (float)(b - a));
        gr->vox_alb[3 * v] = alb.x;
        gr->vox_alb[3 * v + 1] = alb.y;
        gr->vox_alb[3 * v + 2] = alb.z;
        float len = gb_vec3_length(ns);
        ns = len > 0.0f ? gb_vec3_scale(ns, 1.0f / len) : gb_oct_decode(rec->n_oct[gr->vox_recs[a]]);
        gr->vox_n[3 * v] = ns.x;
        gr->vox_n[3 * v + 1] = ns.y;
        gr->vox_n[3 * v + 2] = ns.z;
        float o = 0.0f;
        for (uint32_t k = a; k < b; k++)
            o += gb_gbgi_plane_offset(&grid, vkeys[v], ld3(rec->pos, gr->vox_recs[k]), ns);
        gr->vox_o[v] = o / (float)(b - a);
        gr->vox_count[v] = b - a;
        gr->vox_mat[v] = gb_voxel_key_material(vkeys[v]);
        gb_bsdf fb = material_bsdf(&sc->materials[gr->vox_mat[v]], alb);
        gr->vox_k[v] = gb_bins_k(&fb);
        gr->node_off[v + 1] = gr->node_off[v] + gr->vox_k[v] * gr->vox_k[v];
    }
    gr->num_nodes = gr->node_off[nv];
    /* 3. Target node of each continuation: the bin of the next record's voxel facing back. */
    for (uint32_t i = 0; i < n; i++) {
        gr->rec_node[i] = GB_ID_NONE;
        if (!(rec->mat[i] & GB_REC_HAS_NEXT) || i + 1 >= n)
            continue;
        uint32_t u = gr->rec_voxel[i + 1];
        gb_frame f = gb_frame_from_normal(ld3(gr->vox_n, u));
        gb_vec3 back = gb_frame_to_local(f, gb_vec3_neg(gb_oct_decode(rec->wb_oct[i])));
        gr->rec_node[i] = gr->node_off[u] + gb_bin_index(back, gr->vox_k[u]);
    }
    /* 4. Edges (source voxel, target node): dense ids, then a CSR by source. */
    ekeys = gb_malloc_array(n ? n : 1, sizeof(uint64_t));
    rec_edge = gb_malloc_array(n ? n : 1, sizeof(uint32_t));
    uint32_t *idx = gb_malloc_array(n ? n : 1, sizeof(uint32_t));
    uint32_t ne_in = 0;
    if (!ekeys || !rec_edge || !idx) {
        gb_free(idx);
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for edges");
        goto fail;
    }
    for (uint32_t i = 0; i < n; i++)
        if (gr->rec_node[i] != GB_ID_NONE) {
            ekeys[ne_in] = gb_edge_key_pack(gr->rec_voxel[i], gr->rec_node[i]);
            idx[ne_in++] = i;
        }
    uint32_t *eid = gb_malloc_array(ne_in ? ne_in : 1, sizeof(uint32_t));
    if (!eid) {
        gb_free(idx);
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for edges");
        goto fail;
    }
    st = dense_ids(ekeys, ne_in, eid, &gr->num_edges, &eu);
    for (uint32_t i = 0; i < n; i++)
        rec_edge[i] = GB_ID_NONE;
    for (uint32_t k = 0; k < ne_in; k++)
        rec_edge[idx[k]] = eid[k];
    gb_free(eid);
    gb_free(idx);
    if (st)
        goto fail;
    uint32_t ne = gr->num_edges;
    /* CSR by source voxel; edges renumbered into source order (stable in dense-id order). */
    edge_src = gb_malloc_array(ne ? ne : 1, sizeof(uint32_t));
    if (!edge_src) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for edges");
        goto fail;
    }
    for (uint32_t e = 0; e < ne; e++)
        edge_src[e] = gb_edge_key_src(eu[e]);
    uint32_t *order = NULL;
    if ((st = group_by(edge_src, ne, nv, &gr->edge_off, &order)))
        goto fail;
    uint32_t *rank = gb_malloc_array(ne ? ne : 1, sizeof(uint32_t));
    gr->edge_dst = gb_malloc_array(ne ? ne : 1, sizeof(uint32_t));
    gr->w_off = gb_malloc_array((size_t)ne + 1, sizeof(uint32_t));
    if (!rank || !gr->edge_dst || !gr->w_off) {
        gb_free(rank);
        gb_free(order);
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for edges");
        goto fail;
    }
    for (uint32_t k = 0; k < ne; k++) {
        rank[order[k]] = k;
        gr->edge_dst[k] = gb_edge_key_dst(eu[order[k]]);
    }
    gb_free(order);
    for (uint32_t i = 0; i < n; i++)
        if (rec_edge[i] != GB_ID_NONE)
            rec_edge[i] = rank[rec_edge[i]];
    gb_free(rank);
    gr->w_off[0] = 0;
    for (uint32_t v = 0; v < nv; v++)
        for (uint32_t e = gr->edge_off[v]; e < gr->edge_off[v + 1]; e++)
            gr->w_off[e + 1] = gr->w_off[e] + gr->vox_k[v] * gr->vox_k[v];
    gr->w = gb_calloc((size_t)gr->w_off[ne] * 3 + 3, sizeof(float));
    gr->d = gb_calloc((size_t)gr->num_nodes * 3 + 3, sizeof(float));
    gr->l = gb_calloc((size_t)gr->num_nodes * 3 + 3, sizeof(float));
    if (!gr->w || !gr->d || !gr->l) {
        st = gb_errorf(GB_NOMEM, "gbgi: out of host memory for the transfer weights");
        goto fail;
    }
    /* 5. D[v,b] and W[e,b] with the voxel's representative BSDF (DESIGN §5), record order, each
     * record in the frame of its own normal (as gb_gbgi_weights). */
    for (uint32_t v = 0; v < nv; v++) {
        uint32_t k = gr->vox_k[v], nb = k * k;
        float inv_n = 1.0f / (float)gr->vox_count[v];
        gb_bsdf fb = material_bsdf(&sc->materials[gr->vox_mat[v]], ld3(gr->vox_alb, v));
        gb_frame fv = gb_frame_from_normal(ld3(gr->vox_n, v));
        for (uint32_t b = 0; b < nb; b++) {
            gb_vec3 wo_w = gb_frame_to_world(fv, gb_bin_center(b, k)), wo = wo_w;
            gb_vec3 dsum = gb_v3s(0.0f);
            uint32_t code = 0;
            gb_frame f = fv;
            for (uint32_t q = gr->vox_rec_off[v]; q < gr->vox_rec_off[v + 1]; q++) {
                uint32_t i = gr->vox_recs[q];
                if (q == gr->vox_rec_off[v] || rec->n_oct[i] != code) {
                    code = rec->n_oct[i];
                    f = gb_frame_from_normal(gb_oct_decode(code));
                    wo = gb_frame_to_local(f, wo_w);
                }
                gb_vec3 wl = gb_frame_to_local(f, gb_oct_decode(rec->wl_oct[i]));
                gb_vec3 wb = gb_frame_to_local(f, gb_oct_decode(rec->wb_oct[i]));
                gb_vec3 fl = gb_bsdf_eval(&fb, wo, wl);
                gb_vec3 fbv = gb_vec3_scale(gb_bsdf_eval(&fb, wo, wb), gb_reuse_cos_over_q(gb_fabsf(wb.z), rec->inv_qb[i]));
                dsum = gb_vec3_add(dsum, gb_vec3_scale(gb_vec3_mul(fl, ld3(rec->ll, i)), gb_fabsf(wl.z)));
                dsum = gb_vec3_add(dsum, gb_vec3_mul(fbv, ld3(rec->eb, i)));
                if (rec_edge[i] != GB_ID_NONE) {
                    uint32_t wi = gr->w_off[rec_edge[i]] + b;
                    gb_vec3 add = gb_vec3_scale(gb_vec3_mul(fbv, ld3(rec->tb, i)), inv_n);
                    gr->w[3 * wi] += add.x;
                    gr->w[3 * wi + 1] += add.y;
                    gr->w[3 * wi + 2] += add.z;
                }
            }
            uint32_t node = gr->node_off[v] + b;
            gr->d[3 * node] = dsum.x * inv_n;
            gr->d[3 * node + 1] = dsum.y * inv_n;
            gr->d[3 * node + 2] = dsum.z * inv_n;
        }
    }
    /* 6. Energy bound: a row of the transfer operator (node (v,b), per channel) sums to at most
     * 1 for any energy-conserving BSDF; a noisy estimate above it is scaled back to 1, so that
     * the depth slices can never grow (the Neumann series converges). */
    for (uint32_t v = 0; v < nv; v++) {
        uint32_t nb = gr->vox_k[v] * gr->vox_k[v];
        for (uint32_t b = 0; b < nb; b++)
            for (int c = 0; c < 3; c++) {
                float sum = 0.0f;
                for (uint32_t e = gr->edge_off[v]; e < gr->edge_off[v + 1]; e++)
                    sum += gr->w[3 * (gr->w_off[e] + b) + c];
                if (sum > 1.0f)
                    for (uint32_t e = gr->edge_off[v]; e < gr->edge_off[v + 1]; e++)
                        gr->w[3 * (gr->w_off[e] + b) + c] /= sum;
            }
    }
    gr->vox_key = vkeys; /* kept for the camera-only samples' lookups */
    vkeys = NULL;
fail:
    gb_free(keys);
    gb_free(vkeys);
    gb_free(ekeys);
    gb_free(eu);
    gb_free(rec_edge);
    gb_free(edge_src);
    if (st)
        gb_graph_free(gr);
    return st;
}

uint32_t gb_graph_transfer_host(gb_graph *gr, uint32_t max_slices)
{
    size_t nn = (size_t)gr->num_nodes * 3;
    float *prev = gb_malloc_array(nn + 3, sizeof(float)), *cur = gb_malloc_array(nn + 3, sizeof(float));
    uint32_t slices = 0;
    if (!prev || !cur) {
        gb_free(prev);
        gb_free(cur);
        return 0;
    }
    memcpy(gr->l, gr->d, nn * sizeof(float));
    memcpy(prev, gr->d, nn * sizeof(float));
    slices = max_slices >= 1 ? 1 : 0;
    double total = 0.0;
    for (size_t i = 0; i < nn; i++)
        total += gr->l[i];
    for (uint32_t s = 2; s <= max_slices; s++) {
        double slice = 0.0;
        for (uint32_t v = 0; v < gr->num_voxels; v++) {
            uint32_t nb = gr->vox_k[v] * gr->vox_k[v];
            for (uint32_t b = 0; b < nb; b++) {
                float acc[3] = {0.0f, 0.0f, 0.0f};
                for (uint32_t e = gr->edge_off[v]; e < gr->edge_off[v + 1]; e++) {
                    const float *w = &gr->w[3 * (gr->w_off[e] + b)];
                    const float *x = &prev[3 * gr->edge_dst[e]];
                    acc[0] += w[0] * x[0];
                    acc[1] += w[1] * x[1];
                    acc[2] += w[2] * x[2];
                }
                uint32_t node = gr->node_off[v] + b;
                for (int c = 0; c < 3; c++) {
                    cur[3 * node + c] = acc[c];
                    gr->l[3 * node + c] += acc[c];
                    slice += acc[c];
                }
            }
        }
        float *t = prev;
        prev = cur;
        cur = t;
        slices = s;
        total += slice;
        /* Early stop: this slice added less than 1e-6 of what is there; later ones add less
         * still unless the graph's albedo exceeds 1, which the weights' bounds exclude. */
        if (!(slice > 1e-6 * total))
            break;
    }
    gb_free(prev);
    gb_free(cur);
    return slices;
}

/* The voxels' keys in an open-addressing table of their ids, for lookups by key. */
typedef struct vox_index {
    uint32_t *slot, mask;
    const uint64_t *keys;
} vox_index;

static int vox_index_build(vox_index *x, const gb_graph *gr)
{
    uint32_t cap = 16;
    while (cap < 2 * (uint64_t)gr->num_voxels + 16)
        cap *= 2;
    x->slot = gb_malloc_array(cap, sizeof(uint32_t));
    x->mask = cap - 1;
    x->keys = gr->vox_key;
    if (!x->slot)
        return 0;
    for (uint32_t i = 0; i < cap; i++)
        x->slot[i] = GB_ID_NONE;
    for (uint32_t v = 0; v < gr->num_voxels; v++) {
        uint32_t t = hash_slot(gr->vox_key[v], x->mask);
        while (x->slot[t] != GB_ID_NONE)
            t = (t + 1) & x->mask;
        x->slot[t] = v;
    }
    return 1;
}

static uint32_t vox_find(const vox_index *x, uint64_t k)
{
    if (k == GB_KEY_EMPTY)
        return GB_ID_NONE;
    uint32_t t = hash_slot(k, x->mask);
    while (x->slot[t] != GB_ID_NONE && x->keys[x->slot[t]] != k)
        t = (t + 1) & x->mask;
    return x->slot[t];
}

/* Whether voxels v and u see the light alike (gb_gbgi_lit_agree): their record counts and lit
 * record counts (lits, one per voxel). */
static int voxels_see_alike(const gb_graph *gr, const float *lits, uint32_t v, uint32_t u)
{
    return gb_gbgi_lit_agree((float)(gr->vox_rec_off[v + 1] - gr->vox_rec_off[v]), lits[v],
                             (float)(gr->vox_rec_off[u + 1] - gr->vox_rec_off[u]), lits[u]);
}

/* Each record's light sample scaled by its voxel's coverage factor (gb_cover_light, as
 * gb_gbgi_cover). Returns NULL when out of memory. */
static float *covered_light(const gb_records *rec, const gb_graph *gr)
{
    float *ll = gb_malloc_array(3 * (size_t)rec->count + 3, sizeof(float));
    if (!ll)
        return NULL;
    if (rec->count)
        memcpy(ll, rec->ll, 3 * sizeof(float) * rec->count);
    for (uint32_t v = 0; v < gr->num_voxels; v++) {
        uint32_t a = gr->vox_rec_off[v], n = gr->vox_rec_off[v + 1] - a, codes[GB_COVER_S];
        gb_vec3 ns[GB_COVER_S];
        uint32_t s = gb_cover_subset(gr->vox_recs, rec->n_oct, a, n, ns, codes);
        int flat = gb_cover_flat(codes, s);
        for (uint32_t q = a; q < a + n; q++) {
            uint32_t i = gr->vox_recs[q];
            if ((ll[3 * i] == 0.0f && ll[3 * i + 1] == 0.0f && ll[3 * i + 2] == 0.0f) ||
                (flat && rec->n_oct[i] == codes[0]))
                continue;
            float f = gb_cover_light(ns, codes, s, rec->n_oct[i], gb_oct_decode(rec->wl_oct[i]));
            for (int c = 0; c < 3; c++)
                ll[3 * i + c] *= f;
        }
    }
    return ll;
}

/* w times voxel u's three vectors (at src, src + stride, src + 2·stride) turned into v's
 * normal frame, added to dst, dst + stride, dst + 2·stride. */
static void add_rotated(float *dst, const float *src, int stride, const gb_graph *gr, uint32_t u, uint32_t v, float w)
{
    for (int c = 0; c < 3; c++) {
        gb_vec3 x = gb_v3(src[stride * c], src[stride * c + 1], src[stride * c + 2]);
        if (u != v)
            x = gb_vec3_rotate_between(x, ld3(gr->vox_n, u), ld3(gr->vox_n, v));
        dst[stride * c] += w * x.x;
        dst[stride * c + 1] += w * x.y;
        dst[stride * c + 2] += w * x.z;
    }
}

/* floats per voxel of the irradiance vectors g (irradiance_vectors, below) */
#define GV 22
/* per voxel: 9 sums in world directions, the record count, 3 sums of own cosines; then the
 * emission continuations found, per channel 3 sums in world directions and 1 of own cosines;
 * then the sum of squares of the records' own irradiance luminance (gb_gbgi_ring_weight) */
#define GI 26

/* Adds the sums (GI floats) of neighbour (dx, dy, dz) of voxel v, turned into v's normal frame,
 * to s where it exists, shares v's split flag and sees the light alike; as add_neighbour in
 * gbgi/gather.cl. */
static void add_neighbour(float *s, const float *g, const float *gi, const vox_index *x, const gb_graph *gr,
                          const float *lits, uint32_t v, int dx, int dy, int dz)
{
    uint32_t u = vox_find(x, gb_gbgi_neighbour_key(gr->vox_key[v], dx, dy, dz));
    if (u == GB_ID_NONE || g[GV * (size_t)u + 21] != g[GV * (size_t)v + 21] || !voxels_see_alike(gr, lits, v, u))
        return;
    add_rotated(s, &gi[GI * (size_t)u], 3, gr, u, v, 1.0f);
    for (int k = 9; k < 13; k++)
        s[k] += gi[GI * (size_t)u + k];
    s[25] += gi[GI * (size_t)u + 25];
}

/* Adds the ring around voxel v (the 5×5×5 block less the 3×3×3 one, the cells its plane can
 * cross: gb_gbgi_slab_cell) to v's neighbourhood sums s, weighted by gb_gbgi_ring_weight; as
 * gb_gbgi_smooth. */
static void add_ring(float *s, const float *g, const float *gi, const vox_index *x, const gb_graph *gr,
                     const float *lits, uint32_t v, float z2)
{
    float t[GI] = {0};
    gb_vec3 n = ld3(gr->vox_n, v);
    for (int c = 0; c < GB_GBGI_RING_CELLS; c++) {
        int dx, dy, dz;
        gb_gbgi_ring_cell(c, &dx, &dy, &dz);
        if (gb_gbgi_slab_cell(dx, dy, dz, n, gr->vox_o[v]))
            add_neighbour(t, g, gi, x, gr, lits, v, dx, dy, dz);
    }
    float w = gb_gbgi_ring_weight(z2, s[9], gb_vec3_luminance(gb_v3(s[10], s[11], s[12])), s[25], t[9],
                                  gb_vec3_luminance(gb_v3(t[10], t[11], t[12])), t[25]);
    if (w > 0.0f) {
        for (int k = 0; k < 13; k++)
            s[k] += t[k] * w;
        s[25] += t[25] * w;
    }
}

/* Irradiance vectors of every voxel (gbgi/irradiance.h): GV floats per voxel, the direct ones
 * g[GV·v + 3c + k] (light samples, ll: scaled by covered_light, of the voxel's own records),
 * the indirect ones (T, c) per channel at g[GV·v + 9 + 4c] (T, 3 floats, then c; gb_tangential):
 * continuations times L averaged over the records of its 3×3×3 neighbourhood that see the light
 * alike, and of the ring around it (add_ring; not with GB_GBGI_NO_RING), each neighbour's turned
 * into v's normal frame (x: the voxel index; its own alone with GB_GBGI_SHARP_INDIRECT), plus
 * the emission its own continuations found through refraction (where GB_GBGI_CHAIN_MIN records
 * found some), and g[GV·v + 21] = 1 for a mostly diffuse voxel, whose samples are weighted by the diffuse coupling g(n_v·ω) (g(cos) at each
 * record's own normal for c); as gb_gbgi_irradiance and gb_gbgi_smooth in gbgi/gather.cl. *lits_out
 * gets each voxel's lit record count (gb_gbgi_record_lit) for the tent filter's same test. */
static float *irradiance_vectors(const gb_scene *sc, const gb_records *rec, const float *ll_cov, const gb_graph *gr,
                                 const vox_index *x, uint32_t flags, float z2, float **lits_out)
{
    float *g = gb_calloc((size_t)gr->num_voxels * GV + GV, sizeof(float));
    float *gi = gb_calloc((size_t)gr->num_voxels * GI + GI, sizeof(float));
    float *lits = gb_calloc((size_t)gr->num_voxels + 1, sizeof(float)); /* lit records per voxel */
    if (!g || !gi || !lits) {
        gb_free(g);
        gb_free(gi);
        gb_free(lits);
        return NULL;
    }
    for (uint32_t v = 0; v < gr->num_voxels; v++) {
        uint32_t a = gr->vox_rec_off[v], z = gr->vox_rec_off[v + 1];
        gb_bsdf fb = material_bsdf(&sc->materials[gr->vox_mat[v]], ld3(gr->vox_alb, v));
        gb_vec3 nv = ld3(gr->vox_n, v);
        int split = gb_bsdf_mostly_diffuse(&fb);
        float acc[9] = {0}, ind_acc[9] = {0}, own_acc[3] = {0}, em_acc[12] = {0}, q2 = 0.0f;
        uint32_t lit = 0, chains = 0;
        for (uint32_t q = a; q < z; q++) {
            uint32_t i = gr->vox_recs[q];
            gb_vec3 wl = gb_oct_decode(rec->wl_oct[i]), wb = gb_oct_decode(rec->wb_oct[i]);
            gb_vec3 ll = ld3(ll_cov, i), em = gb_vec3_scale(ld3(rec->eb, i), rec->inv_qb[i]), ind = gb_v3s(0.0f);
            lit += (uint32_t)gb_gbgi_record_lit(rec->ll, rec->mat, i, rec->count);
            if (gr->rec_node[i] != GB_ID_NONE)
                ind = gb_vec3_scale(gb_vec3_mul(ld3(rec->tb, i), ld3(gr->l, gr->rec_node[i])), rec->inv_qb[i]);
            chains += (rec->mat[i] & GB_REC_CHAIN_EMIT) != 0;
            if (!(rec->mat[i] & GB_REC_CHAIN_EMIT)) { /* no refraction: averaged as bounce light */
                ind = gb_vec3_add(ind, em);
                em = gb_v3s(0.0f);
            }
            gb_vec3 nr = gb_oct_decode(rec->n_oct[i]);
            float ww, wo = gb_gbgi_bounce_weights(&fb, split, nr, nv, wb, &ww);
            gb_vec3 rown = gb_vec3_scale(ind, wo); /* this record's own irradiance (for q2) */
            if (rec->mat[i] & GB_REC_WIDE_LIGHT) { /* a wide light's sample: bounce light (as gb_gbgi_irradiance) */
                float wwl, wol = gb_gbgi_bounce_weights(&fb, split, nr, nv, wl, &wwl);
                const float lw[3] = {ll.x, ll.y, ll.z};
                rown = gb_vec3_add(gb_vec3_scale(ll, wol), rown);
                for (int c = 0; c < 3; c++) {
                    own_acc[c] += lw[c] * wol;
                    ind_acc[3 * c] += wl.x * lw[c] * wwl;
                    ind_acc[3 * c + 1] += wl.y * lw[c] * wwl;
                    ind_acc[3 * c + 2] += wl.z * lw[c] * wwl;
                }
                ll = gb_v3s(0.0f);
            }
            if (split)
                ll = gb_vec3_scale(ll, gb_irradiance_weight(&fb, gb_vec3_dot(nv, wl)));
            float y = gb_vec3_luminance(rown);
            q2 += y * y;
            gb_vec3 ino = gb_vec3_scale(ind, wo), eo = gb_vec3_scale(em, wo);
            ind = gb_vec3_scale(ind, ww);
            em = gb_vec3_scale(em, ww);
            const float lc[3] = {ll.x, ll.y, ll.z}, dc[3] = {ind.x, ind.y, ind.z}, oc[3] = {ino.x, ino.y, ino.z};
            const float ec[3] = {em.x, em.y, em.z}, eoc[3] = {eo.x, eo.y, eo.z};
            for (int c = 0; c < 3; c++) {
                acc[3 * c] += wl.x * lc[c];
                acc[3 * c + 1] += wl.y * lc[c];
                acc[3 * c + 2] += wl.z * lc[c];
                ind_acc[3 * c] += wb.x * dc[c];
                ind_acc[3 * c + 1] += wb.y * dc[c];
                ind_acc[3 * c + 2] += wb.z * dc[c];
                own_acc[c] += oc[c];
                em_acc[4 * c] += wb.x * ec[c];
                em_acc[4 * c + 1] += wb.y * ec[c];
                em_acc[4 * c + 2] += wb.z * ec[c];
                em_acc[4 * c + 3] += eoc[c];
            }
        }
        /* Light found through refraction by fewer than GB_GBGI_CHAIN_MIN records: averaged
         * with the bounce light after all. */
        if (chains < GB_GBGI_CHAIN_MIN)
            for (int c = 0; c < 3; c++) {
                for (int k = 0; k < 3; k++)
                    ind_acc[3 * c + k] += em_acc[4 * c + k];
                own_acc[c] += em_acc[4 * c + 3];
                for (int k = 0; k < 4; k++)
                    em_acc[4 * c + k] = 0.0f;
            }
        float inv_n = 1.0f / (float)(z - a);
        for (int k = 0; k < 9; k++) {
            g[GV * (size_t)v + k] = acc[k] * inv_n;
            gi[GI * (size_t)v + k] = ind_acc[k];
        }
        for (int c = 0; c < 3; c++)
            gi[GI * (size_t)v + 10 + c] = own_acc[c];
        for (int k = 0; k < 12; k++)
            gi[GI * (size_t)v + 13 + k] = em_acc[k];
        g[GV * (size_t)v + 21] = split ? 1.0f : 0.0f;
        gi[GI * (size_t)v + 9] = (float)(z - a);
        gi[GI * (size_t)v + 25] = q2;
        lits[v] = (float)lit;
    }
    for (uint32_t v = 0; v < gr->num_voxels; v++) {
        float s[GI] = {0};
        if ((flags & GB_GBGI_SHARP_INDIRECT) || !x->slot) {
            for (int k = 0; k < GI; k++)
                s[k] = gi[GI * (size_t)v + k];
        } else {
            for (int c = 0; c < 27; c++) {
                int dx = c % 3 - 1, dy = (c / 3) % 3 - 1, dz = c / 9 - 1;
                if (gb_gbgi_slab_cell(dx, dy, dz, ld3(gr->vox_n, v), gr->vox_o[v]))
                    add_neighbour(s, g, gi, x, gr, lits, v, dx, dy, dz);
            }
            if (!(flags & GB_GBGI_NO_RING))
                add_ring(s, g, gi, x, gr, lits, v, z2);
        }
        float inv = s[9] > 0.0f ? 1.0f / s[9] : 0.0f, inv_own = 1.0f / gi[GI * (size_t)v + 9];
        gb_vec3 nv = ld3(gr->vox_n, v);
        const float *em = &gi[GI * (size_t)v + 13]; /* the voxel's own emission found (as gb_gbgi_smooth) */
        for (int c = 0; c < 3; c++) {
            gb_vec3 t = gb_vec3_add(gb_tangential(gb_vec3_scale(ld3(s, c), inv), nv),
                                    gb_tangential(gb_vec3_scale(gb_v3(em[4 * c], em[4 * c + 1], em[4 * c + 2]), inv_own), nv));
            float *o = &g[GV * (size_t)v + 9 + 4 * c];
            o[0] = t.x;
            o[1] = t.y;
            o[2] = t.z;
            o[3] = s[10 + c] * inv + em[4 * c + 3] * inv_own;
        }
    }
    gb_free(gi);
    *lits_out = lits;
    return g;
}

/* Voxel of each camera-only record (GB_ID_NONE when no record made it): its key looked up among
 * the voxels' keys. Returns NULL when out of memory. */
static uint32_t *query_voxels(const gb_records *qrec, const vox_index *x, gb_gbgi_params grid)
{
    uint32_t nq = qrec->count;
    uint32_t *qv = gb_malloc_array(nq ? nq : 1, sizeof(uint32_t));
    if (!qv)
        return NULL;
    for (uint32_t q = 0; q < nq; q++)
        qv[q] = vox_find(x, gb_gbgi_voxel_key(&grid, ld3(qrec->pos, q), gb_oct_decode(qrec->n_oct[q]),
                                              qrec->mat[q] & GB_REC_MAT_MASK));
    return qv;
}

/* Irradiance vectors at pos through the tent filter (gb_gbgi_tent_corners; as gb_gbgi_gather):
 * the voxels that exist, share v's split flag and see the light as v does (gb_gbgi_lit_agree;
 * lits: lit records per voxel), weights renormalised, the indirect ones turned into v's normal
 * frame: out[0..9) direct, out[9..21) indirect (T, c per channel). Box filter: v's own. */
static void irradiance_at_pos(const vox_index *x, const gb_graph *gr, const float *g, const float *lits,
                              const gb_gbgi_params *grid, gb_vec3 pos, gb_vec3 n, uint32_t mat, uint32_t v,
                              float out[21])
{
    const float *gv = &g[GV * (size_t)v];
    gb_u64 keys[8];
    float w[8];
    for (int k = 0; k < 21; k++)
        out[k] = gv[k];
    if ((grid->flags & GB_GBGI_BOX_FILTER) || !x->slot || !gb_gbgi_tent_corners(grid, pos, n, mat, keys, w))
        return;
    /* A refined voxel (not among the corners, which are at the unrefined level) keeps its own. */
    int own = 0;
    for (int c = 0; c < 8; c++)
        own |= keys[c] == x->keys[v];
    if (!own)
        return;
    float acc[21] = {0}, wsum = 0.0f;
    for (int c = 0; c < 8; c++) {
        uint32_t u = vox_find(x, keys[c]);
        if (u == GB_ID_NONE || g[GV * (size_t)u + 21] != gv[21] ||
            !voxels_see_alike(gr, lits, v, u))
            continue;
        for (int k = 0; k < 9; k++)
            acc[k] += w[c] * g[GV * (size_t)u + k];
        add_rotated(&acc[9], &g[GV * (size_t)u + 9], 4, gr, u, v, w[c]);
        for (int k = 0; k < 3; k++)
            acc[12 + 4 * k] += w[c] * g[GV * (size_t)u + 12 + 4 * k];
        wsum += w[c];
    }
    if (wsum > 0.0f)
        for (int k = 0; k < 21; k++)
            out[k] = acc[k] / wsum;
}

uint64_t gb_graph_gather_host(const gb_scene *sc, const gb_records *rec, const gb_records *qrec,
                              const gb_samples *smp, const gb_graph *gr, gb_gbgi_params grid, uint32_t gather_m,
                              uint64_t seed, uint32_t samples_per_pixel, uint32_t aa, int exact, double *sums)
{
    uint64_t nonfinite = 0;
    vox_index vx;
    int have_index = vox_index_build(&vx, gr);
    float *lits = NULL;
    float *ll_own = covered_light(rec, gr);
    const float *ll = ll_own ? ll_own : rec->ll; /* out of memory: the light samples unscaled */
    float *g = exact ? NULL : irradiance_vectors(sc, rec, ll, gr, &vx, grid.flags, grid.ring_z2, &lits);
    uint32_t *qv = have_index && qrec && qrec->count ? query_voxels(qrec, &vx, grid) : NULL;
    if (!exact && !g)
        exact = 1; /* out of memory for the vectors: the sample-by-sample gather needs none */
    gb_vec3 path_c = gb_v3s(0.0f); /* the gathered colour of the last path sample */
    for (uint32_t j = 0; j < smp->count; j++) {
        uint32_t r = smp->first[j];
        if (aa > 1 && j % aa == 0)
            path_c = gb_v3s(0.0f);
        if (r == GB_ID_NONE)
            continue;
        int query = (r & GB_SAMPLE_QUERY) != 0;
        uint32_t q = r & ~GB_SAMPLE_QUERY;
        uint32_t v = query ? (qv ? qv[q] : GB_ID_NONE) : gr->rec_voxel[r];
        gb_vec3 c;
        if (v == GB_ID_NONE) {
            c = path_c; /* a camera-only sample whose voxel holds no record (as on the device) */
        } else {
            gb_vec3 nx = gb_oct_decode(query ? qrec->n_oct[q] : rec->n_oct[r]);
            const gb_bsdf *fx = &smp->bsdf[j];
            gb_vec3 xpos = query ? ld3(qrec->pos, q) : ld3(rec->pos, r);
            uint32_t xmat = (query ? qrec->mat[q] : rec->mat[r]) & GB_REC_MAT_MASK;
            float gv[21] = {0};
            /* The filtered irradiance vectors, where they are used: Lambert samples, split voxels;
             * the direct and the indirect ones each clamped at the sample's normal. */
            if (!exact && ((fx->flags & GB_BSDF_LAMBERT) || g[GV * (size_t)v + 21] != 0.0f))
                irradiance_at_pos(&vx, gr, g, lits, &grid, xpos, nx, xmat, v, gv);
            gb_vec3 e = gb_vec3_add(gb_irradiance_at(nx, ld3(gv, 0), ld3(gv, 1), ld3(gv, 2)),
                                    gb_indirect_at(nx, gb_v3(gv[9], gv[10], gv[11]), gb_v3(gv[13], gv[14], gv[15]),
                                                   gb_v3(gv[17], gv[18], gv[19]), gb_v3(gv[12], gv[16], gv[20])));
            if (!exact && (fx->flags & GB_BSDF_LAMBERT)) {
                c = gb_vec3_mul(gb_vec3_mul(e, gb_vec3_scale(fx->base_color, GB_INV_PI)), ld3(smp->chain, j));
            } else {
                gb_frame f = gb_frame_from_normal(nx);
                gb_vec3 wo = gb_frame_to_local(f, gb_oct_decode(query ? qrec->wo_oct[q] : rec->wo_oct[r]));
                uint32_t a = gr->vox_rec_off[v], nrec = gr->vox_rec_off[v + 1] - a;
                uint32_t m = (gather_m && gather_m < nrec) ? gather_m : nrec;
                gb_rng rng = gb_rng_init(seed ^ 0x5bd1e995u, j, 0x9a7e);
                float u = gb_rng_float(&rng);
                gb_bsdf_wo fwo = gb_bsdf_wo_make(fx, wo);
                gb_vec3 cd = gb_v3s(0.0f);
                int diffuse = 1;
                if (!exact && g[GV * (size_t)v + 21] != 0.0f) {
                    /* Split gather of a mostly diffuse voxel (as gb_gbgi_gather). */
                    cd = gb_vec3_mul(e, gb_vec3_scale(fx->base_color, gb_split_diffuse_kd(&fwo)));
                    diffuse = 0;
                    m = gb_split_gather_m(m);
                }
                c = gb_v3s(0.0f);
                for (uint32_t t = 0; t < m; t++) {
                    /* Stratified subset when N > M: one sample from each of M strata, weight 1/M. */
                    uint32_t k = m == nrec ? t : (uint32_t)(((float)t + u) * (float)nrec / (float)m);
                    if (k >= nrec)
                        k = nrec - 1;
                    uint32_t i = gr->vox_recs[a + k];
                    gb_vec3 wl = gb_frame_to_local(f, gb_oct_decode(rec->wl_oct[i]));
                    gb_vec3 wb = gb_frame_to_local(f, gb_oct_decode(rec->wb_oct[i]));
                    gb_vec3 fl = gb_bsdf_eval_wo_lobes(fx, &fwo, wl, diffuse);
                    c = gb_vec3_add(c, gb_vec3_scale(gb_vec3_mul(fl, ld3(ll, i)), gb_fabsf(wl.z)));
                    gb_vec3 fbv = gb_vec3_scale(gb_bsdf_eval_wo_lobes(fx, &fwo, wb, diffuse),
                                                gb_reuse_cos_over_q(gb_fabsf(wb.z), rec->inv_qb[i]));
                    gb_vec3 in = ld3(rec->eb, i);
                    if (gr->rec_node[i] != GB_ID_NONE)
                        in = gb_vec3_add(in, gb_vec3_mul(ld3(rec->tb, i), ld3(gr->l, gr->rec_node[i])));
                    c = gb_vec3_add(c, gb_vec3_mul(fbv, in));
                }
                c = gb_vec3_mul(gb_vec3_add(cd, gb_vec3_scale(c, 1.0f / (float)m)), ld3(smp->chain, j));
            }
        }
        if (!query)
            path_c = c;
        if (!gb_vec3_is_finite(c)) {
            nonfinite++;
            continue;
        }
        uint32_t pixel = j / samples_per_pixel;
        sums[3 * (size_t)pixel] += c.x;
        sums[3 * (size_t)pixel + 1] += c.y;
        sums[3 * (size_t)pixel + 2] += c.z;
    }
    gb_free(qv);
    gb_free(vx.slot);
    gb_free(g);
    gb_free(lits);
    gb_free(ll_own);
    return nonfinite;
}
