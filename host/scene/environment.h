/* SPDX-License-Identifier: MIT */
#ifndef GB_SCENE_ENVIRONMENT_H
#define GB_SCENE_ENVIRONMENT_H

#include <stdint.h>

#include "common/vec.h"
#include "core/status.h"
#include "scene/scene.h"

/* The environment light (DESIGN §2): radiance arriving from infinitely far away, a function of
 * direction only, given as an equirectangular (lat-long) map or as a constant colour. It is
 * one more light: next-event estimation samples it (gb_environment_sample), and paths that
 * escape the scene see it (gb_environment_eval).
 *
 * The lat-long convention is Cycles' Environment Texture (Equirectangular projection) seen
 * through Blender's glTF axis change (a glTF direction (x, y, z) is Blender's (x, −z, y): glTF
 * +Y up is Blender +Z), so that a Blender
 * world's HDR file lights the exported scene as it lights the .blend in Cycles. Cycles maps a
 * Blender direction b to u = 0.5 − atan2(b.y, b.x)/(2π), v = 1 − acos(b.z)/π, and reads the
 * image with v = 0 on its bottom row. In glTF coordinates, for a unit direction d (pointing
 * from the scene toward the sky) and a rotation of α about the up axis:
 *
 *   d' = Ry(α)·d = (d.x cos α + d.z sin α,  d.y,  −d.x sin α + d.z cos α)
 *   s  = 0.5 + atan2(d'.z, d'.x) / (2π)         column = s · width   (u of Cycles)
 *   t  = acos(d'.y) / π                         row    = t · height  (1 − v of Cycles)
 *
 * with row 0 the image's top row (as stored in the file) at the zenith, glTF +Y. So the
 * image's centre column looks along glTF +X, its left edge along −X, the column at s = 0.75
 * along glTF +Z (Blender −Y), s = 0.25 along −Z (Blender +Y). The rotation α is that of a
 * Mapping node (type Point) with Z rotation α on the Environment Texture's vector in Blender:
 * Blender's Rz(α) is glTF's Ry(α), so a positive α turns the lookup direction
 * counter-clockwise seen from above and the world's features clockwise (the map's centre
 * moves from glTF +X toward +Z, Blender's −Y); a fixed direction's s moves by −α/(2π). Texels are read bilinearly (Cycles' default "Linear"), their
 * centres at ((i + ½)/width, (j + ½)/height), wrapping in s and clamped in t. */

typedef struct gb_environment {
    int width, height;      /* texels of the map; 0 × 0 for a constant colour */
    float *rgb;             /* 3 floats per texel, row 0 at the zenith, × strength */
    float color[3];         /* the constant radiance × strength (no map) */
    float cos_rot, sin_rot; /* of α, the rotation about the up axis */
    /* Importance sampling of a map: a piecewise-constant density on the unit square of (s, t),
     * one cell per texel, proportional to the texel's luminance (the bilinear lookup's mean
     * over the cell, so that no cell the lookup lights has density 0) × sin θ of its row, as
     * pbrt and Mitsuba do. The marginal picks a row, the conditional a column of that row. */
    float *cell_pdf;        /* width·height: the density on the unit square (its mean is 1) */
    float *row_cdf;         /* height + 1 entries, 0 … 1 */
    float *col_cdf;         /* height · (width + 1) entries, each row 0 … 1 */
    double flux;            /* ∫ luminance(L) dω over the sphere: the light's power (with the
                             * scene's cross-section πR², gb_tracer's emitter table) */
    gb_env_settings settings; /* what it was made from (the stats JSON) */
} gb_environment;

/* Makes the environment of settings s: its map read from s->map (OpenEXR through OpenEXRCore,
 * or Radiance .hdr through stb_image, told apart by their first bytes) when GB_ENV_SET_MAP,
 * else the constant s->color; either times s->strength and turned by s->rotate_deg. An
 * unreadable or invalid map is GB_IO, GB_EXR or GB_UNSUPPORTED, a non-finite texel GB_RANGE
 * (its file, column, row and channel named); negative texels (filtering artefacts of some
 * maps) are clamped to 0 with one warning that counts them. On failure *out is NULL. */
gb_status gb_environment_load(const gb_env_settings *s, gb_environment **out);

/* The same from texels in memory: width × height RGB triples (row 0 at the zenith), copied;
 * width = height = 0 for the constant s->color. name is used in messages. */
gb_status gb_environment_create(const char *name, int width, int height, const float *rgb,
                                const gb_env_settings *s, gb_environment **out);

/* The settings of a render: those of base (the scene's extras) with each field that over (the
 * command line) gives replacing base's; a map and a colour replace each other. GB_USAGE (logged)
 * when a strength or rotation is left with neither map nor colour to act on. */
gb_status gb_env_settings_merge(const gb_env_settings *base, const gb_env_settings *over, gb_env_settings *out);

/* Frees an environment; NULL does nothing. */
void gb_environment_free(gb_environment *env);

/* The lat-long mapping of a unit direction in the map's own frame (no rotation): s, t in [0, 1]
 * as in the comment above; and its inverse. */
void gb_environment_dir_to_st(gb_vec3 d, float *s, float *t);
gb_vec3 gb_environment_st_to_dir(float s, float t);

/* Radiance arriving from unit direction dir (world space, toward the sky). */
gb_vec3 gb_environment_eval(const gb_environment *env, gb_vec3 dir);

/* Draws a direction from the sampling distribution with the uniforms u0 (row), u1 (column):
 * *dir, its radiance *le and its solid-angle pdf *pdf = p(s, t) / (2π² sin θ), uniform over
 * the sphere for a constant colour. Returns 0 when nothing can be drawn (a black map, a
 * sample at a pole). */
int gb_environment_sample(const gb_environment *env, float u0, float u1, gb_vec3 *dir, gb_vec3 *le, float *pdf);

/* Solid-angle pdf with which gb_environment_sample() draws unit direction dir. */
float gb_environment_pdf(const gb_environment *env, gb_vec3 dir);

#endif
