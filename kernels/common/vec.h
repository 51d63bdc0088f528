/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_VEC_H
#define GB_COMMON_VEC_H

#include "common/compat.h"

/* A small vector layer with the same names on host and device. gb_vec3 is three scalars on both
 * sides (12 bytes), never float3, so it may also appear in locals shared with host code. */
typedef struct gb_vec3 {
    float x, y, z;
} gb_vec3;

GB_FN gb_vec3 gb_v3(float x, float y, float z)
{
    gb_vec3 r;
    r.x = x;
    r.y = y;
    r.z = z;
    return r;
}
GB_FN gb_vec3 gb_v3s(float s) { return gb_v3(s, s, s); }
GB_FN gb_vec3 gb_vec3_add(gb_vec3 a, gb_vec3 b) { return gb_v3(a.x + b.x, a.y + b.y, a.z + b.z); }
GB_FN gb_vec3 gb_vec3_sub(gb_vec3 a, gb_vec3 b) { return gb_v3(a.x - b.x, a.y - b.y, a.z - b.z); }
GB_FN gb_vec3 gb_vec3_mul(gb_vec3 a, gb_vec3 b) { return gb_v3(a.x * b.x, a.y * b.y, a.z * b.z); }
GB_FN gb_vec3 gb_vec3_scale(gb_vec3 a, float s) { return gb_v3(a.x * s, a.y * s, a.z * s); }
GB_FN gb_vec3 gb_vec3_neg(gb_vec3 a) { return gb_v3(-a.x, -a.y, -a.z); }
/* a + b*s */
GB_FN gb_vec3 gb_vec3_madd(gb_vec3 a, gb_vec3 b, float s)
{
    return gb_v3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s);
}
GB_FN float gb_vec3_dot(gb_vec3 a, gb_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
GB_FN gb_vec3 gb_vec3_cross(gb_vec3 a, gb_vec3 b)
{
    return gb_v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
GB_FN float gb_vec3_length(gb_vec3 a) { return gb_sqrtf(gb_vec3_dot(a, a)); }
GB_FN gb_vec3 gb_vec3_normalize(gb_vec3 a)
{
    float l = gb_vec3_length(a);
    return l > 0.0f ? gb_vec3_scale(a, 1.0f / l) : a;
}
GB_FN float gb_vec3_max_comp(gb_vec3 a) { return gb_fmaxf(a.x, gb_fmaxf(a.y, a.z)); }
GB_FN float gb_vec3_luminance(gb_vec3 a) { return 0.2126f * a.x + 0.7152f * a.y + 0.0722f * a.z; }
GB_FN int gb_vec3_is_finite(gb_vec3 a) { return gb_isfinite(a.x) && gb_isfinite(a.y) && gb_isfinite(a.z); }
GB_FN gb_vec3 gb_vec3_lerp(gb_vec3 a, gb_vec3 b, float t)
{
    return gb_v3(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, a.z + (b.z - a.z) * t);
}

/* Loads/stores element i of a packed float[3] array. */
GB_FN gb_vec3 gb_vec3_load(GB_GLOBAL const float *p, gb_u32 i)
{
    return gb_v3(p[3 * i + 0], p[3 * i + 1], p[3 * i + 2]);
}
GB_FN void gb_vec3_store(GB_GLOBAL float *p, gb_u32 i, gb_vec3 v)
{
    p[3 * i + 0] = v.x;
    p[3 * i + 1] = v.y;
    p[3 * i + 2] = v.z;
}

/* Orthonormal frame around unit n (Duff et al. 2017, "Building an orthonormal basis, revisited"). */
typedef struct gb_frame {
    gb_vec3 s, t, n;
} gb_frame;

GB_FN gb_frame gb_frame_from_normal(gb_vec3 n)
{
    gb_frame f;
    float sign = gb_copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z);
    float b = n.x * n.y * a;
    f.s = gb_v3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    f.t = gb_v3(b, sign + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
}
GB_FN gb_vec3 gb_frame_to_local(gb_frame f, gb_vec3 v)
{
    return gb_v3(gb_vec3_dot(v, f.s), gb_vec3_dot(v, f.t), gb_vec3_dot(v, f.n));
}
GB_FN gb_vec3 gb_frame_to_world(gb_frame f, gb_vec3 v)
{
    return gb_vec3_add(gb_vec3_add(gb_vec3_scale(f.s, v.x), gb_vec3_scale(f.t, v.y)), gb_vec3_scale(f.n, v.z));
}

#if GB_DEVICE
/* Sums of a vector's lanes, in the order written, read back from private memory. Written as
 * lane reads (v.x + v.y), clang's vector combining turns them into shufflevectors with
 * undefined mask lanes, on which Oclgrind 21.10's --uninitialized check reads 4 GiB past the
 * operand and crashes (tools/oclgrind-check.sh); to Oclgrind vstore4 is an opaque call. PoCL
 * inlines it into the same lane reads. */
GB_FN uint gb_uint4_sum(uint4 v)
{
    uint a[4];
    vstore4(v, 0, a);
    return a[0] + a[1] + a[2] + a[3];
}
GB_FN float gb_float4_sum3(float4 v)
{
    float a[4];
    vstore4(v, 0, a);
    return a[0] + a[1] + a[2];
}
#endif

#endif
