/* SPDX-License-Identifier: MIT */
#ifndef GB_GRAPH_GBGI_H
#define GB_GRAPH_GBGI_H

#include <stdint.h>

#include "common/bsdf.h"
#include "core/status.h"
#include "gbgi/params.h"
#include "image/film.h"
#include "trace/render.h"

/* gbgi options on top of gb_render_opts (DESIGN §4–§7). */
typedef struct gb_gbgi_opts {
    float voxel_px;       /* a voxel covers about this many pixels at its camera distance
                           * (0: gb_gbgi_auto_voxel_px of the render's spp) */
    uint32_t gather;      /* M: at most this many voxel samples per pixel sample (0 = all) */
    float near_specular;  /* GGX α below which a vertex continues the chain, unvoxelised */
    int glossy_voxels;    /* voxelise mostly glossy vertices too (else they continue the chain) */
    uint32_t rr_depth;    /* path depth from which record continuations play Russian roulette */
    uint32_t aa;          /* camera samples per path sample: aa − 1 of them only gather (≥ 1) */
    uint32_t round_spp;   /* samples per pixel per round (0 = from the memory budget) */
    uint64_t mem_budget;  /* bytes a round may allocate (host and device) */
    int progressive;      /* shrink voxels from round to round */
    const char *checkpoint; /* film checkpoint path written after each round, or NULL */
    int resume;           /* continue from the checkpoint */
    const char *device;   /* OpenCL device spec, or NULL for the default */
    int host_only;        /* run the graph stages with the host reference instead of OpenCL */
    int exact_gather;     /* Lambertian pixels gather sample by sample too (no irradiance vector) */
    int box_filter;       /* irradiance vectors of the sample's voxel alone (--voxel-filter box) */
    int sharp_indirect;   /* their indirect part from the voxel's own records, not its 3×3×3 neighbourhood */
    int no_ring;          /* ... from the 3×3×3 neighbourhood without the ring around it (gb_gbgi_ring_weight) */
    uint32_t refine;      /* levels a voxel whose records disagree about the light is refined by */
} gb_gbgi_opts;

void gb_gbgi_opts_default(gb_gbgi_opts *g);

/* Statistics of a gbgi render (stats JSON, DESIGN §6 keys). */
typedef struct gb_gbgi_stats {
    uint32_t rounds;
    uint64_t records, voxels, edges, nodes;
    uint32_t slices;         /* transfer slices of the last round */
    uint32_t bytes_per_record;
    uint64_t peak_device_bytes, peak_host_bytes;
    double stage[8];         /* pass1, upload, voxels, edges, csr, transfer, gather, film (seconds) */
    double build_seconds;    /* device selection and kernel builds (reported apart) */
    char device[128];        /* rank 0's */
    double wait_seconds;     /* rank 0: from the end of its own round to the end of the step's
                              * slowest (the ranks' agreement on how the step ended) */
    double reduce_seconds;   /* rank 0: receiving the other ranks' round sums and adding every
                              * round to the film */
} gb_gbgi_stats;

enum { GB_STAGE_PASS1, GB_STAGE_UPLOAD, GB_STAGE_VOXELS, GB_STAGE_EDGES, GB_STAGE_CSR, GB_STAGE_TRANSFER,
       GB_STAGE_GATHER, GB_STAGE_FILM, GB_STAGE_COUNT };

/* Samples per pixel of the next round, left to do, at bytes_per_spp (the larger of host and
 * device bytes a round takes per sample per pixel): what the budget holds (and at most shrink,
 * the largest round known to fit after a device OOM, unless 0), but no more than a 1 GiB
 * working set unless that is under 16 spp (see round.c); with even, the rounds left are made
 * as alike as they can be. At least 1 while left > 0. */
uint32_t gb_gbgi_round_spp(uint32_t left, double bytes_per_spp, uint64_t budget, uint32_t shrink, int even);

/* The ring test's threshold (gb_gbgi_ring_weight) for a round of round_spp samples per pixel
 * that brings the render to total_spp: GB_GBGI_RING_Z2 while the round holds all of them (or
 * at least the first 64), else shrunk by round_spp / total_spp (see round.c). */
float gb_gbgi_ring_z2(uint32_t round_spp, uint64_t total_spp);

/* The default voxel scale (pixels) of a render of spp samples per pixel: 2 from 64 spp on, and
 * 2·(64/spp)^(1/6) below, 4 at 1 spp (see round.c). */
float gb_gbgi_auto_voxel_px(uint64_t spp);

/* Renders with graph-based GI in rounds (DESIGN §1, §7) and adds every round to film. Under
 * MPI (host/dist/dist.h) every rank calls it: the ranks share the rounds and rank 0's film
 * gets them all, as one process's would; the other ranks' films stay black. The counts and
 * peaks in rs and gs are the job's; the stage times are each rank's own. */
gb_status gb_gbgi_render(const gb_tracer *tr, const gb_render_opts *o, const gb_gbgi_opts *g, gb_film *film,
                         gb_render_stats *rs, gb_gbgi_stats *gs);

/* ---- One round's data, exposed for tests and for the OpenCL stages. ---- */


/* Hit records (DESIGN §3) as a structure of arrays. The records of one camera path are
 * consecutive, so a continuation that reaches another record always reaches index + 1. */
typedef struct gb_records {
    uint32_t count, capacity;
    float *pos;        /* 3 per record */
    uint32_t *n_oct;   /* shading normal, octahedral */
    uint32_t *wo_oct;  /* toward the previous vertex */
    uint32_t *mat;     /* material id | GB_REC_* */
    uint32_t *albedo;  /* base colour after textures (gb_albedo_pack) */
    uint32_t *wl_oct;  /* NEE direction ω_L */
    float *ll;         /* 3 per record: V·Le·w_L / q_L (0 when shadowed or no light sample) */
    uint32_t *wb_oct;  /* continuation direction ω_B */
    float *inv_qb;     /* 1 / q_B (defensive mixture pdf); 0 when there is no continuation */
    float *eb;         /* 3 per record: T·w_B·Le found at the end of the continuation segment */
    float *tb;         /* 3 per record: throughput T of the segment (specular chain, roulette) */
} gb_records;

/* Per pixel sample of a round (pixel-major: sample j of pixel p is p·spp + j). */
typedef struct gb_samples {
    uint32_t count, capacity;
    uint32_t *first;   /* index of the first non-specular record, or GB_ID_NONE */
    float *chain;      /* 3 per sample: throughput of the specular chain before it */
    gb_bsdf *bsdf;     /* exact BSDF at the first record (its own textures) */
} gb_samples;

/* The graph of one round (DESIGN §4–§5). Nodes are (voxel, direction bin) pairs: voxel v owns
 * nodes node_off[v] .. node_off[v+1]-1. */
typedef struct gb_graph {
    uint32_t num_voxels, num_nodes, num_edges;
    uint32_t *rec_voxel;   /* per record: dense voxel id */
    uint32_t *rec_node;    /* per record: target node of its continuation (GB_ID_NONE if none) */
    uint32_t *vox_count;   /* per voxel: N (records) */
    uint64_t *vox_key;     /* per voxel: its key (DESIGN §4 packing) */
    uint32_t *vox_rec_off; /* num_voxels+1: records of voxel v in record order (CSR) */
    uint32_t *vox_recs;
    uint32_t *vox_mat;     /* per voxel: material id */
    float *vox_n;          /* 3 per voxel: mean shading normal (unit) */
    float *vox_o;          /* per voxel: its surface's offset from the cell's centre along vox_n, in
                            * cells (mean over its records: gb_gbgi_plane_offset) */
    float *vox_alb;        /* 3 per voxel: mean albedo of its records */
    uint32_t *vox_k;       /* per voxel: k (k×k direction bins; 1 = one bin) */
    uint32_t *node_off;    /* num_voxels+1 */
    uint32_t *edge_off;    /* num_voxels+1: out-edges of v (CSR by source) */
    uint32_t *edge_dst;    /* per edge: destination node */
    uint32_t *w_off;       /* per edge: offset of its k_v² weights in w */
    float *w;              /* 3 per (edge, bin) */
    float *d;              /* 3 per node: direct term D */
    float *l;              /* 3 per node: L = Σ_Δ L_Δ (reflected radiance) */
} gb_graph;

void gb_records_free(gb_records *r);
void gb_samples_free(gb_samples *s);
void gb_graph_free(gb_graph *g);


/* Pass 1 (host, Embree): spp camera paths per pixel with defensive continuation sampling, each
 * with g->aa − 1 camera-only samples beside it (GB_SAMPLE_QUERY). Adds emission seen directly
 * (or through specular chains) to sums (3 doubles per pixel, summed over all spp·aa samples).
 * rows is a caller-owned array of 2·o->height record sets: rows[y] receives the records of
 * image row y, rows[o->height + y] its camera-only records. Record r of row y is record number
 * (records of rows 0..y-1) + r, the numbering of smp->first; camera-only records are numbered
 * the same way among themselves. Sample (pixel p, path s, camera sample k) is smp index
 * (p·spp + s)·aa + k, k = 0 being the path's own. When rec is not NULL it also gets all records
 * concatenated in that order, and qrec the camera-only ones (the host reference's input; the
 * device uploads the rows as they are). rows, rec, qrec and smp keep their memory from round to
 * round (free them with gb_records_free and gb_samples_free at the end). s_base is the number
 * of samples per pixel of the earlier rounds (the pixel jitter's sequence index runs on). */
gb_status gb_gbgi_pass1(const gb_tracer *tr, const gb_render_opts *o, const gb_gbgi_opts *g, uint64_t seed,
                        uint32_t s_base, uint32_t spp, gb_records *rows, gb_records *rec, gb_records *qrec, gb_samples *smp,
                        double *sums, uint64_t *rays, uint64_t *nonfinite);

/* Host reference of the graph stages: build, transfer, gather. */
gb_status gb_graph_build_host(const gb_scene *sc, const gb_records *rec, gb_gbgi_params grid,
                              gb_graph *gr);
uint32_t gb_graph_transfer_host(gb_graph *gr, uint32_t max_slices);
/* Adds each sample's gathered colour to sums; returns how many were dropped as NaN/Inf. */
/* samples_per_pixel = spp·aa; qrec holds the camera-only records (count 0 when aa = 1), whose
 * voxels grid finds (a camera-only sample whose voxel has no record takes the value of its
 * path's own sample). */
uint64_t gb_graph_gather_host(const gb_scene *sc, const gb_records *rec, const gb_records *qrec,
                              const gb_samples *smp, const gb_graph *gr, gb_gbgi_params grid, uint32_t gather_m,
                              uint64_t seed, uint32_t samples_per_pixel, uint32_t aa, int exact, double *sums);

/* Voxel key of a point (GB_KEY_EMPTY when out of range). */
uint64_t gb_grid_key(gb_gbgi_params grid, const float *p, gb_vec3 n, uint32_t material);

#endif
