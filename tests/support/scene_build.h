/* SPDX-License-Identifier: MIT */
#ifndef GB_TESTS_SCENE_BUILD_H
#define GB_TESTS_SCENE_BUILD_H

#include "scene/scene.h"

/* Builds analytic test scenes in memory, without going through glTF. Abort()s on allocation
 * failure (tests only). Free with gb_sb_free(), not gb_scene_free(). */
gb_scene *gb_sb_new(void);
void gb_sb_free(gb_scene *s);

/* A pure Lambert material (specular 0, DESIGN §2) of albedo rgb with optional emission. */
gb_material gb_sb_lambert(float r, float g, float b, float le_r, float le_g, float le_b, int double_sided);
uint32_t gb_sb_add_material(gb_scene *s, gb_material m);

/* A triangle p0 p1 p2 (front face: counter-clockwise, normal (p1-p0)×(p2-p0)), flat normals. */
void gb_sb_triangle(gb_scene *s, const float *p0, const float *p1, const float *p2, uint32_t mat);
/* A quad as two triangles p0 p1 p2 and p0 p2 p3. */
void gb_sb_quad(gb_scene *s, const float *p0, const float *p1, const float *p2, const float *p3, uint32_t mat);
/* The same with TEXCOORD_0 uv[2k], uv[2k+1] at corner pk. */
void gb_sb_quad_uv(gb_scene *s, const float *p0, const float *p1, const float *p2, const float *p3,
                   const float *uv, uint32_t mat);
/* A w × h texture of linear RGBA texels (row 0 = v 0), copied; nearest or bilinear, both axes
 * wrapped with wrap (GB_WRAP_*). Returns its index. */
int gb_sb_add_texture(gb_scene *s, int w, int h, const float *rgba, int nearest, uint32_t wrap);
/* An icosphere subdivided `level` times with smooth (radial) or flat normals; front faces
 * point inward when inward != 0. */
void gb_sb_icosphere(gb_scene *s, const float *center, float radius, int level, uint32_t mat, int inward, int smooth);

/* The six walls of the cube [-half, half]³, front faces inward, flat normals. */
void gb_sb_box_inward(gb_scene *s, float half, uint32_t mat);

void gb_sb_camera(gb_scene *s, const float *origin, const float *forward, const float *up, float yfov);
void gb_sb_point_light(gb_scene *s, const float *pos, float r, float g, float b);
/* A directional light travelling along dir (normalised here), irradiance (r, g, b) in W/m². */
void gb_sb_directional_light(gb_scene *s, const float *dir, float r, float g, float b);

/* Computes bounds; call after adding geometry. */
void gb_sb_finish(gb_scene *s);

/* A finished scene: a tilted light square (emission 4, 2, 1) in front of a camera at the origin
 * looking down −z, its outline crossing pixels at any small resolution; nothing else. For the
 * tests of the emission seen directly (--emit-rays). */
gb_scene *gb_sb_light_square_scene(void);

#endif
