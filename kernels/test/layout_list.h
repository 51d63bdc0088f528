/* SPDX-License-Identifier: MIT */
#ifndef GB_TEST_LAYOUT_LIST_H
#define GB_TEST_LAYOUT_LIST_H

#include "common/bsdf.h"
#include "common/layout.h"
#include "common/material.h"
#include "gbgi/params.h"

/* Every struct that crosses the host/device boundary (passed by value or uploaded as an
 * array), with its fields, in one list: kernels/test/layout_probe.cl writes the device's sizes
 * and offsets in this order and tests/test_layout.c compares them with the host's (STYLE B2).
 * S(type) stands for sizeof(type), F(type, field) for the field's offset. */
#define GB_LAYOUT_LIST(S, F)                                                                     \
    S(gb_graph_params) F(gb_graph_params, n) F(gb_graph_params, mask)                           \
    F(gb_graph_params, num_segments) F(gb_graph_params, num_channels)                            \
    S(gb_csr_params) F(gb_csr_params, n) F(gb_csr_params, num_segments)                          \
    F(gb_csr_params, shift) F(gb_csr_params, buckets) F(gb_csr_params, chunk)                    \
    F(gb_csr_params, tiles) F(gb_csr_params, flags) F(gb_csr_params, chunk_bits)                 \
    S(gb_gbgi_params) F(gb_gbgi_params, cam) F(gb_gbgi_params, h0) F(gb_gbgi_params, jitter)     \
    F(gb_gbgi_params, level_scale) F(gb_gbgi_params, num_records) F(gb_gbgi_params, num_edges)   \
    F(gb_gbgi_params, num_samples) F(gb_gbgi_params, num_materials) F(gb_gbgi_params, eb_scale)  \
    F(gb_gbgi_params, tb_scale) F(gb_gbgi_params, seed_hi) F(gb_gbgi_params, flags)              \
    F(gb_gbgi_params, aa) F(gb_gbgi_params, refine) F(gb_gbgi_params, ring_z2)                                                \
    S(gb_material) F(gb_material, base_color) F(gb_material, metallic) F(gb_material, emissive)  \
    F(gb_material, roughness) F(gb_material, specular_color) F(gb_material, specular)            \
    F(gb_material, transmission) F(gb_material, ior) F(gb_material, flags)                       \
    F(gb_material, base_color_tex) F(gb_material, metal_rough_tex) F(gb_material, normal_tex)    \
    F(gb_material, normal_scale) F(gb_material, base_alpha) F(gb_material, alpha_cutoff)         \
    F(gb_material, alpha_mode) F(gb_material, clearcoat) F(gb_material, clearcoat_roughness)     \
    F(gb_material, clearcoat_tex) F(gb_material, clearcoat_rough_tex)                            \
    S(gb_bsdf) F(gb_bsdf, base_color) F(gb_bsdf, metallic) F(gb_bsdf, specular_color)            \
    F(gb_bsdf, specular) F(gb_bsdf, alpha) F(gb_bsdf, transmission) F(gb_bsdf, ior)              \
    F(gb_bsdf, flags) F(gb_bsdf, clearcoat) F(gb_bsdf, clearcoat_alpha)

#endif
