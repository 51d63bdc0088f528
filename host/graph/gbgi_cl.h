/* SPDX-License-Identifier: MIT */
#ifndef GB_GRAPH_GBGI_CL_H
#define GB_GRAPH_GBGI_CL_H

#include "graph/gbgi.h"

/* The graph stages of a gbgi round on an OpenCL device (kernels/gbgi/gbgi.cl with the hash,
 * scan and CSR kernels of graph/graph.cl). */
typedef struct gb_gbgi_device gb_gbgi_device;

/* Selects the device (spec as `--device`), builds the programs with the options the scene needs
 * (-DGB_LAMBERT_ONLY when every material is pure Lambert) and uploads the materials. On success
 * *out is owned by the caller (gb_gbgi_device_destroy); on failure it is NULL and the fault is
 * logged (GB_NO_PLATFORM, GB_NO_DEVICE, GB_MISSING_EXTENSION, GB_KERNEL_BUILD, ...). */
gb_status gb_gbgi_device_create(const gb_scene *sc, const char *spec, gb_gbgi_device **out);
void gb_gbgi_device_destroy(gb_gbgi_device *dev);

/* Name of the device, and the largest allocation and memory it has. */
const char *gb_gbgi_device_name(const gb_gbgi_device *dev);
uint64_t gb_gbgi_device_memory(const gb_gbgi_device *dev, uint64_t *max_alloc);
uint64_t gb_gbgi_device_peak_bytes(const gb_gbgi_device *dev);

/* Round statistics filled by gb_gbgi_device_round(). */
typedef struct gb_gbgi_round_stats {
    uint32_t voxels, nodes, edges, slices;
    uint64_t nonfinite; /* gathered samples dropped as NaN/Inf */
    double stage[GB_STAGE_COUNT];
} gb_gbgi_round_stats;

/* Uploads the round's records, num_rows sets numbered in order as gb_gbgi_pass1() leaves them
 * (64 bytes each on the device: eb and tb as half floats), the camera-only records of qrows
 * (num_rows sets, params.aa camera samples per path sample) and samples, builds the graph, runs
 * up to max_slices transfer slices and the primary gather, and
 * adds each sample's colour to sums (3 doubles per pixel; sample j belongs to pixel j / spp).
 * Device allocation failures return GB_DEVICE_OOM with everything released, so that the caller
 * can halve the round (DESIGN §7). */
gb_status gb_gbgi_device_round(gb_gbgi_device *dev, const gb_records *rows, const gb_records *qrows,
                               uint32_t num_rows, const gb_samples *smp, gb_gbgi_params params, uint32_t max_slices,
                               double *sums, gb_gbgi_round_stats *rs);

/* Converts a float to an IEEE half (round to nearest even; overflow to ±inf, NaN kept). */
uint16_t gb_half_from_float(float f);
float gb_half_to_float(uint16_t h);

#endif
