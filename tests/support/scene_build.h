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

/* Gives s an environment (scene/environment.h): a map of w × h texels (rgb: 3 floats each, row 0
 * at the zenith) or, with w = h = 0, the constant colour; times strength, turned by rotate_deg.
 * gb_sb_free() frees it. */
void gb_sb_environment(gb_scene *s, int w, int h, const float *rgb, const float *color, float strength,
                       float rotate_deg);

/* Texels (3 floats each, malloc'd) of a w × h test sky that nothing about it is symmetric: a sky
 * brightening from blue at the horizon toward white at the zenith, its four quadrants of longitude
 * tinted differently, a dim brown ground below the horizon, and a small sun (radiance ~100, of
 * radius 1.2 texel heights: about 5 texels) 35° above the horizon at s = 0.6, which gives a
 * horizontal plane about as much light as the rest of the sky. */
float *gb_sb_sky_texels(int w, int h);

/* A finished scene: a Lambertian plane of albedo (r, g, b) (2 km square, front face up, y = 0)
 * seen straight down from 1 m above it; it sees the sky (all of its upper hemisphere) and
 * nothing else, so its radiance is ρ/π·E everywhere (E: gb_sb_env_irradiance_up). */
gb_scene *gb_sb_sky_plane_scene(float r, float g, float b);

/* Irradiance E[3] of an upward surface (normal +Y) under env: ∫ L(ω) cos θ dω over the upper
 * hemisphere, by the midpoint rule on a 1500 × 3000 θ×φ grid (the test sky's sun spans ~5000 of
 * its cells: ~1e-4 accurate). */
struct gb_environment;
void gb_sb_env_irradiance_up(const struct gb_environment *env, double *E);

/* Computes bounds; call after adding geometry. */
void gb_sb_finish(gb_scene *s);

/* A finished scene: a tilted light square (emission 4, 2, 1) in front of a camera at the origin
 * looking down −z, its outline crossing pixels at any small resolution; nothing else. For the
 * tests of the emission seen directly (--emit-rays). */
gb_scene *gb_sb_light_square_scene(void);

#endif
