/* SPDX-License-Identifier: MIT */
/* Scene ownership (alloc/free) and texture decoding to linear float RGBA. */
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "scene/environment.h"
#include "scene/scene_internal.h"

gb_scene *gb_scene_alloc(const char *path)
{
    gb_scene *s = gb_calloc(1, sizeof *s);
    if (!s)
        return NULL;
    size_t n = strlen(path);
    s->path = gb_malloc(n + 1);
    if (!s->path) {
        gb_free(s);
        return NULL;
    }
    memcpy(s->path, path, n + 1);
    return s;
}

void gb_scene_free(gb_scene *scene)
{
    if (!scene)
        return;
    for (uint32_t i = 0; i < scene->num_textures; i++)
        gb_free(scene->textures[i].rgba);
    gb_free(scene->textures);
    gb_free(scene->path);
    gb_free(scene->positions);
    gb_free(scene->normals);
    gb_free(scene->uvs);
    gb_free(scene->uvs1);
    gb_free(scene->colors);
    gb_free(scene->tex_maps);
    gb_free(scene->indices);
    gb_free(scene->tri_material);
    gb_free(scene->materials);
    gb_free(scene->lights);
    gb_free(scene->cameras);
    gb_environment_free(scene->env);
    gb_free(scene);
}

void gb_tex_map_transform(gb_tex_map *map, float offset_u, float offset_v, float rotation, float scale_u,
                          float scale_v)
{
    /* The rows of T·R·S, R the extension's rotation matrix (cos, sin; −sin, cos) in the order
     * its GLSL writes it (and the glTF sample viewer and three.js apply it). */
    double c = cos((double)rotation), s = sin((double)rotation);
    map->transformed = 1u;
    map->m[0] = (float)(c * scale_u);
    map->m[1] = (float)(s * scale_v);
    map->m[2] = offset_u;
    map->m[3] = (float)(-s * scale_u);
    map->m[4] = (float)(c * scale_v);
    map->m[5] = offset_v;
}

float gb_srgb_to_linear(float c)
{
    /* IEC 61966-2-1: linear segment below 0.04045, then the 2.4 power with offset. */
    if (c <= 0.04045f)
        return c / 12.92f;
    return powf((c + 0.055f) / 1.055f, 2.4f);
}

gb_status gb_scene_texture_decode(const void *pixels, int width, int height, int bits, int srgb,
                                  gb_texture *out)
{
    size_t n = (size_t)width * (size_t)height;
    out->width = width;
    out->height = height;
    out->rgba = gb_malloc_array(n, 4 * sizeof(float));
    if (!out->rgba)
        return GB_NOMEM;
    /* A lookup table per 8-bit value keeps the decode exact and cheap. */
    float lut8[256], lin8[256];
    for (int i = 0; i < 256; i++) {
        lin8[i] = (float)i / 255.0f;
        lut8[i] = srgb ? gb_srgb_to_linear(lin8[i]) : lin8[i];
    }
    if (bits == 16) {
        const uint16_t *p = pixels;
        for (size_t i = 0; i < 4 * n; i++) {
            float v = (float)p[i] / 65535.0f;
            out->rgba[i] = (srgb && (i & 3) != 3) ? gb_srgb_to_linear(v) : v;
        }
    } else {
        const uint8_t *p = pixels;
        for (size_t i = 0; i < 4 * n; i++)
            out->rgba[i] = (i & 3) != 3 ? lut8[p[i]] : lin8[p[i]];
    }
    return GB_OK;
}

void gb_scene_recenter(gb_scene *scene, const float *origin)
{
    float o[3] = {origin[0], origin[1], origin[2]};
    for (uint32_t i = 0; i < scene->num_vertices; i++)
        for (int k = 0; k < 3; k++)
            scene->positions[3 * i + k] -= o[k];
    for (uint32_t c = 0; c < scene->num_cameras; c++)
        for (int k = 0; k < 3; k++)
            scene->cameras[c].origin[k] -= o[k];
    for (uint32_t l = 0; l < scene->num_lights; l++)
        for (int k = 0; k < 3; k++)
            scene->lights[l].position[k] -= o[k];
    for (int k = 0; k < 3; k++) {
        scene->bounds_min[k] -= o[k];
        scene->bounds_max[k] -= o[k];
    }
}
