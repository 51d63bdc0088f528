/* SPDX-License-Identifier: MIT */
#ifndef GB_SCENE_SCENE_H
#define GB_SCENE_SCENE_H

#include <stddef.h>
#include <stdint.h>

#include "common/material.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { GB_WRAP_REPEAT = 0, GB_WRAP_CLAMP = 1, GB_WRAP_MIRROR = 2 };

/* One texture: an image decoded to linear float RGBA (4 floats per texel, row 0 = top row of the
 * image, i.e. texture coordinate v = 0) with its glTF sampler. */
typedef struct gb_texture {
    int width, height;
    float *rgba;
    uint32_t wrap_s, wrap_t; /* GB_WRAP_* */
    uint32_t nearest;        /* 1: nearest-neighbour magnification, else bilinear */
} gb_texture;

/* The texture references of a material (the *_tex fields of gb_material), in gb_scene.tex_maps. */
enum { GB_TEX_BASE_COLOR = 0, GB_TEX_METAL_ROUGH, GB_TEX_EMISSIVE, GB_TEX_NORMAL, GB_TEX_CLEARCOAT,
       GB_TEX_CLEARCOAT_ROUGH, GB_TEX_SLOTS };

/* How one texture reference maps a surface point to texture coordinates: the UV set (texCoord,
 * or KHR_texture_transform's texCoord override) and, when transformed, KHR_texture_transform's
 * affine map uv' = T·R·S·uv as a 2×3 matrix in rows: u' = m[0]·u + m[1]·v + m[2],
 * v' = m[3]·u + m[4]·v + m[5] (see gb_tex_map_transform). */
typedef struct gb_tex_map {
    uint32_t texcoord;    /* 0: TEXCOORD_0, 1: TEXCOORD_1 */
    uint32_t transformed; /* 0: identity (m unused) */
    float m[6];
} gb_tex_map;

/* KHR_texture_transform's matrix translation × rotation × scale in the rows of gb_tex_map.m:
 * u' = sx·cos·u + sy·sin·v + ox, v' = −sx·sin·u + sy·cos·v + oy (the extension's example: offset
 * (0, 1), rotation π/2, scale ½ maps the unit square onto the image's lower-left quadrant, the
 * image turned 90° clockwise). */
void gb_tex_map_transform(gb_tex_map *map, float offset_u, float offset_v, float rotation, float scale_u,
                          float scale_v);

enum { GB_LIGHT_POINT = 0, GB_LIGHT_SPOT = 1, GB_LIGHT_DIRECTIONAL = 2 };

/* A KHR_lights_punctual light in world space, in radiometric units (DESIGN §2): point and spot
 * intensity is radiant intensity in W/sr, directional is irradiance in W/m², colour × intensity.
 * The file gives them in the spec's photometric units (candela, lux), divided here by
 * GB_LUMENS_PER_WATT, unless it is read with GB_LIGHT_UNITS_RADIOMETRIC. */
typedef struct gb_light {
    uint32_t type;           /* GB_LIGHT_* */
    float position[3];
    float direction[3];      /* unit direction the light travels (the node's -Z) */
    float intensity[3];      /* colour × intensity */
    float inner_cone_cos;    /* spot: cos(innerConeAngle) */
    float outer_cone_cos;    /* spot: cos(outerConeAngle) */
} gb_light;

/* A perspective camera in world space: looks along forward (the node's -Z), up is +Y of the node. */
typedef struct gb_camera {
    float origin[3];
    float right[3], up[3], forward[3]; /* orthonormal */
    float yfov;                        /* vertical field of view, radians, in (0, π) */
    float aspect;                      /* aspectRatio, or 0 when the file gives none */
} gb_camera;

/* Settings of the environment light (DESIGN §2: a lat-long map or a constant colour, one more
 * light), from scenes[0].extras (keys env, env_color, env_strength, env_rotate) or from the
 * command line (--env, --env-color, --env-strength, --env-rotate). */
enum { GB_ENV_SET_MAP = 1u, GB_ENV_SET_COLOR = 2u, GB_ENV_SET_STRENGTH = 4u, GB_ENV_SET_ROTATE = 8u };
#define GB_ENV_PATH_MAX 4096
typedef struct gb_env_settings {
    char map[GB_ENV_PATH_MAX]; /* the map's file (.exr or Radiance .hdr) when GB_ENV_SET_MAP */
    float color[3];            /* constant radiance when GB_ENV_SET_COLOR */
    float strength;            /* multiplies the map or colour (1 unless GB_ENV_SET_STRENGTH) */
    float rotate_deg;          /* about the up axis, as Blender's Mapping node Z rotation */
    uint32_t set;              /* GB_ENV_SET_*: the fields that were given */
} gb_env_settings;

struct gb_environment;

/* A flattened scene: every mesh instance transformed to world space, triangles only. */
typedef struct gb_scene {
    char *path;             /* the file loaded, or "<builtin:cornell>" */
    uint32_t num_vertices;
    uint32_t num_triangles;
    float *positions;       /* 3 per vertex */
    float *normals;         /* 3 per vertex, unit length; flat primitives get their face normal */
    float *uvs;             /* 2 per vertex (TEXCOORD_0, 0 when absent) */
    float *uvs1;            /* 2 per vertex (TEXCOORD_1, 0 when absent), or NULL when no primitive has one */
    float *colors;          /* 4 per vertex (COLOR_0 as linear RGBA, 1 when absent), or NULL when no
                             * primitive has one: multiplies baseColor and its alpha */
    uint32_t *indices;      /* 3 per triangle, each < num_vertices */
    uint32_t *tri_material; /* per triangle, < num_materials */
    uint32_t num_materials;
    gb_material *materials; /* a default material is appended for primitives without one */
    gb_tex_map *tex_maps;   /* GB_TEX_SLOTS per material (slot GB_TEX_* of material m at
                             * m·GB_TEX_SLOTS + slot), or NULL: every texture through TEXCOORD_0 */
    uint32_t num_textures;
    gb_texture *textures;
    uint32_t num_lights;
    gb_light *lights;
    uint32_t num_cameras;   /* ≥ 1: with no camera node the loader frames the bounds from +Z */
    gb_camera *cameras;
    int width, height, max_depth; /* scenes[0].extras, 0 when absent */
    gb_env_settings env_extras;   /* scenes[0].extras' environment (set = 0: none), its map's
                                   * path resolved against the scene's folder */
    struct gb_environment *env;   /* the environment light, owned; NULL: none (a miss is black).
                                   * The loader leaves it NULL: the caller makes it from
                                   * env_extras and its options (gb_environment_load) */
    float bounds_min[3], bounds_max[3];
} gb_scene;

/* Luminous efficacy that turns KHR_lights_punctual's photometric units into radiometric ones
 * (W/sr = cd / 683, W/m² = lux / 683): the constant of Blender's glTF importer and exporter, the
 * peak of the photopic curve at 555 nm. */
#define GB_LUMENS_PER_WATT 683.0

/* How the intensity of KHR_lights_punctual lights is read. */
typedef enum gb_light_units {
    GB_LIGHT_UNITS_FILE = 0,    /* as scenes[scene].extras.light_units says, else photometric */
    GB_LIGHT_UNITS_PHOTOMETRIC, /* the glTF spec: point and spot in candela, directional in lux */
    GB_LIGHT_UNITS_RADIOMETRIC  /* W/sr and W/m², for files written in those units */
} gb_light_units;

/* Loader options; NULL means all defaults. */
typedef struct gb_scene_opts {
    uint32_t light_units; /* gb_light_units: overrides the file's extras unless GB_LIGHT_UNITS_FILE */
} gb_scene_opts;

/* Loads a glTF 2.0 file (.gltf with external or data-URI buffers, or .glb), validates it and
 * flattens it. On success *out owns all arrays; free it with gb_scene_free(). On failure *out
 * is NULL, the return is GB_GLTF, GB_IO or GB_NOMEM and the log names the file, the object and
 * the index at fault. */
gb_status gb_scene_load(const char *path, const gb_scene_opts *opts, gb_scene **out);

/* Builds the built-in Cornell box from the published Cornell box data (Cornell University
 * Program of Computer Graphics): the measured room, two blocks and the ceiling light. */
gb_status gb_scene_cornell(gb_scene **out);

/* Moves the whole scene by -origin (positions, cameras, punctual lights, bounds), so that the
 * camera at origin renders in camera-relative coordinates: float precision then follows the
 * distance to the camera, not to the world origin (a scene 1e5 units away renders like one at
 * 0). Subtracting nearby floats is exact, so no geometry moves relative to the rest. */
void gb_scene_recenter(gb_scene *scene, const float *origin);

/* Frees a scene; NULL does nothing. */
void gb_scene_free(gb_scene *scene);

/* Loads a glTF 2.0 scene from memory (the bytes of a .gltf or .glb file), as gb_scene_load()
 * does for a file. name is used in messages and as scene->path; external URIs resolve inside
 * base_dir (NULL or "": every external URI fails, only data URIs and the GLB chunk work). The
 * caller keeps data. Used by the fuzzer and by tests. */
gb_status gb_scene_load_memory(const char *name, const void *data, size_t size,
                               const char *base_dir, const gb_scene_opts *opts, gb_scene **out);

#ifdef __cplusplus
}
#endif

#endif
