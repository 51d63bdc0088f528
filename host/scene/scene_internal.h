/* SPDX-License-Identifier: MIT */
#ifndef GB_SCENE_SCENE_INTERNAL_H
#define GB_SCENE_SCENE_INTERNAL_H

/* Internal interface between the tinygltf shim (gltf_shim.cpp) and the C parts of the loader
 * (precheck.c, validate.c, texture.c, scene.c). Not for use outside host/scene/. */

#include <stddef.h>
#include <stdint.h>

#include "scene/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest |coordinate| accepted in world space. The voxel keys of DESIGN §4 pack cell indices
 * relative to the scene bounds into 64 bits; 1e7 scene units keeps a 1e-3 unit cell within a
 * 2^34 range per axis, and no float of that size still resolves millimetre detail anyway. */
#define GB_SCENE_MAX_COORD 1e7f

/* Size limits after instancing. They keep a small hostile file (a mesh instanced through a
 * node DAG, a PNG that claims a huge size) from exhausting memory or time; a 2-core renderer
 * has no use for more: 2^24 triangles are ~2 GB of scene and BVH. */
#define GB_SCENE_MAX_TRIANGLES (1u << 24)
#define GB_SCENE_MAX_VERTICES (1u << 24)
#define GB_SCENE_MAX_IMAGE_TEXELS ((size_t)1 << 25) /* 512 MiB as float RGBA */
#define GB_SCENE_MAX_TEXELS ((size_t)1 << 26)       /* decoded images, all together */

/* Deepest JSON nesting accepted before tinygltf parses the text (its JSON library recurses and
 * overflows the stack on very deep input). Real glTF files nest less than 10 levels. */
#define GB_SCENE_MAX_JSON_DEPTH 64

/* Pre-checks the raw file before tinygltf sees it: a GLB header (magic, version 2, total length,
 * chunk 0 = JSON, chunk 1 = BIN, every chunk inside the file) or, for text, the JSON nesting
 * depth outside strings. On success *json / *json_len give the JSON text (inside the GLB for
 * binary files) and *is_glb says which. GB_GLTF with a message naming name otherwise. */
gb_status gb_scene_precheck(const char *name, const uint8_t *data, size_t size, int *is_glb,
                            const uint8_t **json, size_t *json_len);

/* Checks only the JSON nesting depth (outside strings). */
gb_status gb_scene_check_json_depth(const char *name, const uint8_t *json, size_t len);

/* Checks the integer properties of the glTF 2.0 schema (indices, enums, byte offsets, lengths,
 * counts) and a perspective camera's aspectRatio on the raw JSON, where tinygltf would wrap them
 * around or drop them (raw_json.c). GB_GLTF naming the object, its index and the property
 * for a value that is not a non-negative integer in range. When an integer is written as a
 * decimal or with an exponent ("1.0", "1e2", which glTF allows and tinygltf drops), *fixed gets
 * the JSON with such values written as plain integers (gb_malloc, *fixed_len bytes, the caller
 * frees it); otherwise *fixed is NULL. Warns about a node with both matrix and TRS, whose TRS
 * tinygltf drops. Malformed JSON passes unchanged, for tinygltf to report. */
gb_status gb_scene_check_raw_json(const char *name, const uint8_t *json, size_t len, char **fixed,
                                      size_t *fixed_len);

/* Finishes a flattened scene in place: replaces zero-length normals by the face normal (one
 * warning), drops degenerate triangles (one warning with the count), checks coordinates against
 * GB_SCENE_MAX_COORD, computes the bounds, fails on an empty scene, synthesises a camera when
 * there is none and warns when nothing emits. name is used in messages. */
gb_status gb_scene_finish(gb_scene *scene, const char *name);

/* Converts 8- or 16-bit RGBA pixels (4 channels, row 0 = top) to linear float RGBA in *out
 * (out->rgba allocated with gb_malloc). srgb applies the exact sRGB decoding curve to RGB;
 * alpha is always linear. GB_NOMEM on allocation failure. */
gb_status gb_scene_texture_decode(const void *pixels, int width, int height, int bits, int srgb,
                                  gb_texture *out);

/* The exact sRGB electro-optical transfer function (IEC 61966-2-1), for one channel in [0,1]. */
float gb_srgb_to_linear(float c);

/* Allocates an empty scene with path copied (gb_calloc); NULL on out of memory. */
gb_scene *gb_scene_alloc(const char *path);

#ifdef __cplusplus
}
#endif

#endif
