/* SPDX-License-Identifier: MIT */
/* The gbgi round on the device (DESIGN §4–§6), one program, in the order a round runs its stages:
 * voxels (keys, refinement, voxel statistics and direction bins), nodes and edges, the
 * depth-sliced transfer, and the gather. The hashing, scans and CSR builds between them are
 * graph/graph.cl's, included at the end so that one program build serves a render. Feature
 * options:
 *   -DGB_LAMBERT_ONLY  every material of the scene is pure Lambert: f = base/π, one bin per
 *                      voxel, and the full glTF BSDF is not compiled. */
#pragma OPENCL FP_CONTRACT OFF
#include "gbgi/voxels.cl"
#include "gbgi/edges.cl"
#include "gbgi/transfer.cl"
#include "gbgi/gather.cl"

/* The graph kernels (hash, scan, CSR, sums, sweep) in the same program. */
#include "graph/graph.cl"
