/* SPDX-License-Identifier: MIT */
/* Checks on the raw bytes of a scene file that tinygltf 2.7 does not survive: its JSON library
 * recurses once per nesting level (deep input overflows the stack), and its GLB reader trusts
 * the BIN chunk length by 8 bytes too many. Everything here runs before tinygltf is called. */
#include <string.h>

#include "core/log.h"
#include "scene/scene_internal.h"

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

gb_status gb_scene_check_json_depth(const char *name, const uint8_t *json, size_t len)
{
    int depth = 0, in_string = 0;
    for (size_t i = 0; i < len; i++) {
        uint8_t c = json[i];
        if (in_string) {
            if (c == '\\')
                i++; /* skip the escaped character, whatever it is */
            else if (c == '"')
                in_string = 0;
            continue;
        }
        if (c == '"') {
            in_string = 1;
        } else if (c == '[' || c == '{') {
            if (++depth > GB_SCENE_MAX_JSON_DEPTH)
                return gb_errorf(GB_GLTF, "%s: JSON nesting deeper than %d levels at byte %zu",
                                 name, GB_SCENE_MAX_JSON_DEPTH, i);
        } else if (c == ']' || c == '}') {
            if (depth > 0)
                depth--;
        }
    }
    return GB_OK;
}

gb_status gb_scene_precheck(const char *name, const uint8_t *data, size_t size, int *is_glb,
                            const uint8_t **json, size_t *json_len)
{
    *is_glb = 0;
    *json = NULL;
    *json_len = 0;
    if (size >= 4 && memcmp(data, "glTF", 4) == 0) {
        *is_glb = 1;
        if (size < 20)
            return gb_errorf(GB_GLTF, "%s: GLB header truncated (%zu bytes, need 20)", name, size);
        uint32_t version = rd32(data + 4), length = rd32(data + 8);
        uint32_t c0_len = rd32(data + 12), c0_type = rd32(data + 16);
        if (version != 2)
            return gb_errorf(GB_GLTF, "%s: GLB version %u is not supported (need 2)", name,
                             version);
        if (length > size)
            return gb_errorf(GB_GLTF, "%s: GLB length %u exceeds the file size %zu", name, length,
                             size);
        /* The header's length is the file's (GLB §4.2); Blender's importer refuses a file with
         * bytes after it, which tinygltf would silently ignore. */
        if (length < size)
            return gb_errorf(GB_GLTF, "%s: GLB length %u is less than the file size %zu (bytes "
                             "after the GLB)", name, length, size);
        if (length < 20)
            return gb_errorf(GB_GLTF, "%s: GLB length %u is smaller than its header", name,
                             length);
        if (c0_type != 0x4E4F534Au)
            return gb_errorf(GB_GLTF, "%s: GLB chunk 0 is not JSON (type 0x%08x)", name, c0_type);
        if (c0_len < 4 || (uint64_t)c0_len + 20u > length)
            return gb_errorf(GB_GLTF, "%s: GLB chunk 0 length %u exceeds the GLB length %u", name,
                             c0_len, length);
        /* Chunks must end on 4-byte boundaries (GLB §4.4: the JSON padded with spaces). A
         * warning: three.js and Blender's importer read an unpadded JSON chunk, and so does
         * tinygltf (chunk 1 then starts where chunk 0 ends). */
        if (c0_len % 4 != 0)
            gb_warnf("%s: GLB chunk 0 (JSON) length %u is not a multiple of 4 (glTF pads it with "
                     "spaces); read anyway", name, c0_len);
        uint64_t end0 = (uint64_t)c0_len + 20u;
        if (end0 < length) {
            if (end0 + 8u > length)
                return gb_errorf(GB_GLTF, "%s: GLB chunk 1 header truncated at byte %llu", name,
                                 (unsigned long long)end0);
            uint32_t c1_len = rd32(data + end0), c1_type = rd32(data + end0 + 4);
            if (c1_type != 0x004E4942u)
                return gb_errorf(GB_GLTF, "%s: GLB chunk 1 is not BIN (type 0x%08x)", name,
                                 c1_type);
            if (end0 + 8u + c1_len > length)
                return gb_errorf(GB_GLTF, "%s: GLB chunk 1 length %u exceeds the GLB length %u",
                                 name, c1_len, length);
            if (c1_len < 4 || c1_len % 4 != 0)
                return gb_errorf(GB_GLTF, "%s: GLB chunk 1 length %u is not a positive multiple "
                                 "of 4", name, c1_len);
        }
        *json = data + 20;
        *json_len = c0_len;
    } else {
        *json = data;
        *json_len = size;
    }
    if (*json_len > 0xFFFFFFF0u)
        return gb_errorf(GB_GLTF, "%s: JSON larger than 4 GiB", name);
    if (*json_len < 4)
        return gb_errorf(GB_GLTF, "%s: file too short to be glTF (%zu bytes)", name, *json_len);
    return gb_scene_check_json_depth(name, *json, *json_len);
}
