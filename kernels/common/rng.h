/* SPDX-License-Identifier: MIT */
#ifndef GB_COMMON_RNG_H
#define GB_COMMON_RNG_H

#include "common/compat.h"

/* Counter-based random numbers (DESIGN §2): a sample's numbers are a pure function of
 * (seed, pixel, sample index, dimension), so images do not depend on thread count or schedule.
 * The mixer is the splitmix64 finaliser (Steele et al. 2014), which passes BigCrush when fed a
 * counter; the key is built by chaining it over the coordinates. */
GB_FN gb_u64 gb_mix64(gb_u64 z)
{
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9UL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebUL;
    return z ^ (z >> 31);
}

typedef struct gb_rng {
    gb_u64 key;
    gb_u32 dim;
    gb_u32 pad0;
} gb_rng;

/* Starts the stream of one (seed, pixel, sample). */
GB_FN gb_rng gb_rng_init(gb_u64 seed, gb_u32 pixel, gb_u32 sample)
{
    gb_rng r;
    r.key = gb_mix64(gb_mix64(gb_mix64(seed + 0x9e3779b97f4a7c15UL) ^ (gb_u64)pixel) ^ ((gb_u64)sample << 1));
    r.dim = 0;
    r.pad0 = 0;
    return r;
}

GB_FN gb_u32 gb_rng_u32(gb_rng *r)
{
    gb_u64 v = gb_mix64(r->key + 0x9e3779b97f4a7c15UL * (gb_u64)(r->dim + 1u));
    r->dim++;
    return (gb_u32)(v >> 32);
}

/* Uniform float in [0, 1): 24 random bits, so 1.0f is never returned. */
GB_FN float gb_rng_float(gb_rng *r) { return (float)(gb_rng_u32(r) >> 8) * (1.0f / 16777216.0f); }

/* Reverses the bits of a 32-bit word. */
GB_FN gb_u32 gb_reverse_bits(gb_u32 x)
{
    x = (x << 16) | (x >> 16);
    x = ((x & 0x00ff00ffu) << 8) | ((x >> 8) & 0x00ff00ffu);
    x = ((x & 0x0f0f0f0fu) << 4) | ((x >> 4) & 0x0f0f0f0fu);
    x = ((x & 0x33333333u) << 2) | ((x >> 2) & 0x33333333u);
    return ((x & 0x55555555u) << 1) | ((x >> 1) & 0x55555555u);
}

/* Owen scrambling of a [0, 1) fixed-point value by a hash (Burley 2020, "Practical Hash-based
 * Owen Scrambling", JCGT 9(4), after Laine and Karras): in bit-reversed order, adding the
 * seed and xoring with even multiples only ever lets a bit depend on the bits below it, so
 * every digit of the value is flipped by a function of the digits above it: a nested uniform
 * scramble that keeps a (0, 2)-sequence's stratification and makes each point uniform. */
GB_FN gb_u32 gb_owen_scramble(gb_u32 x, gb_u32 seed)
{
    x = gb_reverse_bits(x);
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return gb_reverse_bits(x);
}

/* The second dimension of the Sobol sequence (the first is the bit-reversed index); the two
 * together are a (0, 2)-sequence: every aligned block of 2^m points has one point in each of
 * the 2^m elementary intervals of every shape 2^-a × 2^-(m-a). */
GB_FN gb_u32 gb_sobol_dim1(gb_u32 index)
{
    gb_u32 v = 0x80000000u, x = 0u;
    for (; index; index >>= 1, v ^= v >> 1)
        if (index & 1u)
            x ^= v;
    return x;
}

/* The sub-pixel position of sample `index` of one pixel: the Owen-scrambled Sobol (0, 2)
 * sequence, scrambled independently per (seed, pixel). Any first 2^m samples of a pixel are
 * stratified, so the coverage noise at edges (light outlines, silhouettes) falls as
 * N^-3/2 instead of N^-1; every point is still uniform over the pixel (unbiased). */
GB_FN void gb_pixel_jitter(gb_u64 seed, gb_u32 pixel, gb_u32 index, float *jx, float *jy)
{
    gb_u64 h = gb_mix64(gb_mix64(seed ^ 0x2545f4914f6cdd1dUL) ^ (gb_u64)pixel);
    *jx = (float)(gb_owen_scramble(gb_reverse_bits(index), (gb_u32)h) >> 8) * (1.0f / 16777216.0f);
    *jy = (float)(gb_owen_scramble(gb_sobol_dim1(index), (gb_u32)(h >> 32)) >> 8) * (1.0f / 16777216.0f);
}

#endif
