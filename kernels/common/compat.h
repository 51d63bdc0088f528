/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_COMPAT_H
#define GB_COMMON_COMPAT_H

/* The only switch between OpenCL C 1.2 and host C11 (Cycles' compat.h). Everything in
 * kernels/common/ is written once in the common subset of both languages. Rules: float literals
 * always carry an f (a bare 0.5 is a double in OpenCL C); no float3 in shared structs; math goes
 * through the gb_ names below, which map to the float overloads on the device and to the
 * f-suffixed libm functions on the host. */

#if defined(__OPENCL_VERSION__) || defined(__OPENCL_C_VERSION__)

#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable

#define GB_DEVICE 1
/* tools/oclgrind-check.sh builds the kernels with -DGB_OCLGRIND=1 (oclgrind --build-options).
 * Oclgrind's own optimiser (-Oz) inlines a function that has one call, and marks the struct it
 * returns (the noalias sret argument) with llvm.experimental.noalias.scope.decl, an intrinsic
 * Oclgrind 21.10 cannot run: there, no helper is inlined but those that must be. */
#if defined(GB_OCLGRIND)
#define GB_FN static inline __attribute__((noinline))
#else
#define GB_FN static inline
#endif
/* A helper the compiler must inline: PoCL's clang kept gbgi/gather.cl's add_neighbour, called from two
 * loops, out of line, its accumulators passed through memory (27% of a render's samples in
 * perf at 512², 1 spp); inlined, gb_gbgi_smooth is ~12% faster. Other compilers decide. */
#if defined(__clang__)
#define GB_FN_INLINE static inline __attribute__((always_inline))
#else
#define GB_FN_INLINE static inline
#endif
#define GB_GLOBAL __global
#define GB_CONSTANT __constant
typedef uint gb_u32;
typedef int gb_i32;
typedef ulong gb_u64;
typedef long gb_i64;
typedef ushort gb_u16;

#define gb_sqrtf(x) sqrt(x)
#define gb_fabsf(x) fabs(x)
#define gb_fminf(a, b) fmin(a, b)
#define gb_fmaxf(a, b) fmax(a, b)
#define gb_cosf(x) cos(x)
#define gb_sinf(x) sin(x)
#define gb_tanf(x) tan(x)
#define gb_acosf(x) acos(x)
#define gb_atan2f(y, x) atan2(y, x)
#define gb_expf(x) exp(x)
#define gb_logf_(x) log(x)
#define gb_powf(a, b) pow(a, b)
#define gb_floorf(x) floor(x)
#define gb_isfinite(x) isfinite(x)
#define gb_copysignf(a, b) copysign(a, b)
/* 2^e exactly, for e in [-126, 127]. */
#define gb_pow2f(e) as_float((uint)((e) + 127) << 23)

#else

#include <math.h>
#include <stdint.h>

#define GB_DEVICE 0
#define GB_FN static inline
#define GB_FN_INLINE static inline
#define GB_GLOBAL
#define GB_CONSTANT static const
typedef uint32_t gb_u32;
typedef int32_t gb_i32;
typedef uint64_t gb_u64;
typedef int64_t gb_i64;
typedef uint16_t gb_u16;

#define gb_sqrtf(x) sqrtf(x)
#define gb_fabsf(x) fabsf(x)
/* fminf/fmaxf semantics (a NaN operand yields the other one) without libm calls: GCC cannot
 * inline fminf under strict IEEE rules, and a call per use costs ~10% of a path tracer. */
static inline float gb_fminf(float a, float b) { return (a < b || b != b) ? a : b; }
static inline float gb_fmaxf(float a, float b) { return (a > b || b != b) ? a : b; }
#define gb_cosf(x) cosf(x)
#define gb_sinf(x) sinf(x)
#define gb_tanf(x) tanf(x)
#define gb_acosf(x) acosf(x)
#define gb_atan2f(y, x) atan2f(y, x)
#define gb_expf(x) expf(x)
#define gb_logf_(x) logf(x)
#define gb_powf(a, b) powf(a, b)
#define gb_floorf(x) floorf(x)
#define gb_isfinite(x) isfinite(x)
#define gb_copysignf(a, b) copysignf(a, b)
/* 2^e exactly, for e in [-126, 127]. */
static inline float gb_pow2f(int e)
{
    union { uint32_t u; float f; } v;
    v.u = (uint32_t)(e + 127) << 23;
    return v.f;
}

#endif

#define GB_PI 3.14159265358979323846f
#define GB_INV_PI 0.31830988618379067154f
#define GB_INV_2PI 0.15915494309189533577f
#define GB_INV_4PI 0.07957747154594766788f

GB_FN float gb_clampf(float x, float lo, float hi) { return gb_fminf(gb_fmaxf(x, lo), hi); }
GB_FN float gb_sqr(float x) { return x * x; }
GB_FN float gb_safe_sqrtf(float x) { return gb_sqrtf(gb_fmaxf(x, 0.0f)); }

#endif
