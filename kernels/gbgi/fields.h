/* SPDX-License-Identifier: MIT */
#ifndef GB_GBGI_FIELDS_H
#define GB_GBGI_FIELDS_H

#include "common/vec.h"

/* Reads of the records' and voxels' packed fields in the gbgi kernels (OpenCL C only: the host
 * reference keeps them unpacked). */

/* Reads a record position / RGB triple. */
GB_FN gb_vec3 ld3(const __global float *a, uint i) { return gb_v3(a[3 * i], a[3 * i + 1], a[3 * i + 2]); }
/* Eb and T of record i, stored together as 6 halves (12 bytes: three words, so that the CSR
 * permutation moves them like any other field), each scaled by its round-wide factor. */
GB_FN gb_vec3 ld_eb(const __global half *a, uint i, float s)
{
    return gb_v3(vload_half(6 * i, a) * s, vload_half(6 * i + 1, a) * s, vload_half(6 * i + 2, a) * s);
}
GB_FN gb_vec3 ld_tb(const __global half *a, uint i, float s)
{
    return gb_v3(vload_half(6 * i + 3, a) * s, vload_half(6 * i + 4, a) * s, vload_half(6 * i + 5, a) * s);
}
GB_FN gb_vec3 ld4(const __global float4 *a, uint i)
{
    float4 v = a[i];
    return gb_v3(v.x, v.y, v.z);
}
/* (v, w) as a float4, to store. A function, out of line under Oclgrind (GB_FN): Oclgrind turns
 * the store of a vector built lane by lane into a store of the vector it started from (its
 * lanes undefined) and stores of the lanes, and its --uninitialized check reports the first. */
GB_FN float4 to4(gb_vec3 v, float w) { return (float4)(v.x, v.y, v.z, w); }

#endif
