/* SPDX-License-Identifier: MIT */
/* What tinygltf 2.7 would misread or hide, checked on the raw JSON before it reads it. tinygltf
 * stores indices and enums in an int cast from int64 (node 4294967297 becomes node 1), skips a
 * negative, fractional or too large (> 2^64) byte offset as if it were absent (the accessor then
 * reads from byte 0), drops an index written as 1.0 or 1e0 although glTF 2.0 allows it (§2.5:
 * integers may carry a zero fraction or an exponent) and cannot tell an explicit aspectRatio 0
 * from an absent one, and it drops a node's translation, rotation and scale without a word when
 * the node also has a matrix. This pass knows which properties of the glTF 2.0 schema are
 * integers and
 * - fails a value that is not a number, is negative, has a non-zero fraction, or is beyond what
 *   tinygltf stores exactly (indices and enums 2^31 - 1, byte offsets, lengths and counts
 *   2^64 - 1), naming the object, its index and the property;
 * - rewrites an integral value written as a decimal or with an exponent ("1.0", "1e2", "-0") as
 *   a plain integer, so that tinygltf reads what the file means;
 * - fails a perspective camera whose aspectRatio is not positive (the schema's exclusive minimum)
 *   and an asset version that is not a string;
 * - warns (once) about a node with both matrix and translation/rotation/scale, which glTF 2.0
 *   forbids: three.js and Blender's importer use the matrix, as tinygltf does, so the file is
 *   read, not refused.
 * extras and the extensions it does not know stay unchecked. Malformed JSON is left to tinygltf,
 * whose message names the error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "scene/scene_internal.h"

/* What a JSON value holds, from where it sits in the glTF schema. */
typedef enum json_kind {
    K_NONE, /* not checked (extras, unknown extensions, strings, factors) */
    K_ROOT,
    K_ASSET,
    K_ACCESSOR,
    K_SPARSE,
    K_SPARSE_INDICES,
    K_SPARSE_VALUES,
    K_BUFFER_VIEW,
    K_BUFFER,
    K_IMAGE,
    K_TEXTURE,
    K_SAMPLER,
    K_MATERIAL, /* a material and every object inside it: textureInfo index and texCoord */
    K_MESH,
    K_PRIMITIVE,
    K_ATTRIBUTES, /* attributes and morph targets: every value is an accessor index */
    K_NODE,
    K_NODE_EXTENSIONS,
    K_NODE_LIGHT,
    K_SCENE,
    K_SKIN,
    K_ANIMATION,
    K_CHANNEL,
    K_CHANNEL_TARGET,
    K_ANIMATION_SAMPLER,
    K_CAMERA,
    K_PERSPECTIVE,
    K_INDEX_ARRAY /* children, scene nodes, joints */
} json_kind;

/* The rule for a number. */
typedef enum json_field {
    F_NONE,
    F_INDEX,   /* glTF id or enum: an integer in [0, 2^31 - 1] (tinygltf's int) */
    F_SIZE,    /* byte offset, length, stride, count: an integer in [0, 2^64 - 1] (size_t) */
    F_POSITIVE, /* a number > 0 */
    F_STRING    /* a string (asset versions: tinygltf skips a number there) */
} json_field;

enum { WANT_ANY, WANT_ARRAY, WANT_OBJECT };

typedef struct json_rule {
    json_kind parent;
    const char *key;
    json_kind child;  /* kind of the value, or of the elements of an array */
    json_field field; /* rule for a number value */
    int want;         /* WANT_*: the schema's type for the value */
} json_rule;

static const json_rule k_rules[] = {
    {K_ROOT, "accessors", K_ACCESSOR, F_NONE, WANT_ARRAY},
    {K_ROOT, "bufferViews", K_BUFFER_VIEW, F_NONE, WANT_ARRAY},
    {K_ROOT, "buffers", K_BUFFER, F_NONE, WANT_ARRAY},
    {K_ROOT, "images", K_IMAGE, F_NONE, WANT_ARRAY},
    {K_ROOT, "textures", K_TEXTURE, F_NONE, WANT_ARRAY},
    {K_ROOT, "samplers", K_SAMPLER, F_NONE, WANT_ARRAY},
    {K_ROOT, "materials", K_MATERIAL, F_NONE, WANT_ARRAY},
    {K_ROOT, "meshes", K_MESH, F_NONE, WANT_ARRAY},
    {K_ROOT, "nodes", K_NODE, F_NONE, WANT_ARRAY},
    {K_ROOT, "scenes", K_SCENE, F_NONE, WANT_ARRAY},
    {K_ROOT, "skins", K_SKIN, F_NONE, WANT_ARRAY},
    {K_ROOT, "animations", K_ANIMATION, F_NONE, WANT_ARRAY},
    {K_ROOT, "cameras", K_CAMERA, F_NONE, WANT_ARRAY},
    {K_ROOT, "scene", K_NONE, F_INDEX, WANT_ANY},
    {K_ROOT, "asset", K_ASSET, F_NONE, WANT_OBJECT},
    {K_ASSET, "version", K_NONE, F_STRING, WANT_ANY},
    {K_ASSET, "minVersion", K_NONE, F_STRING, WANT_ANY},
    {K_ACCESSOR, "bufferView", K_NONE, F_INDEX, WANT_ANY},
    {K_ACCESSOR, "byteOffset", K_NONE, F_SIZE, WANT_ANY},
    {K_ACCESSOR, "componentType", K_NONE, F_INDEX, WANT_ANY},
    {K_ACCESSOR, "count", K_NONE, F_SIZE, WANT_ANY},
    {K_ACCESSOR, "sparse", K_SPARSE, F_NONE, WANT_OBJECT},
    {K_SPARSE, "count", K_NONE, F_SIZE, WANT_ANY},
    {K_SPARSE, "indices", K_SPARSE_INDICES, F_NONE, WANT_OBJECT},
    {K_SPARSE, "values", K_SPARSE_VALUES, F_NONE, WANT_OBJECT},
    {K_SPARSE_INDICES, "bufferView", K_NONE, F_INDEX, WANT_ANY},
    {K_SPARSE_INDICES, "byteOffset", K_NONE, F_SIZE, WANT_ANY},
    {K_SPARSE_INDICES, "componentType", K_NONE, F_INDEX, WANT_ANY},
    {K_SPARSE_VALUES, "bufferView", K_NONE, F_INDEX, WANT_ANY},
    {K_SPARSE_VALUES, "byteOffset", K_NONE, F_SIZE, WANT_ANY},
    {K_BUFFER_VIEW, "buffer", K_NONE, F_INDEX, WANT_ANY},
    {K_BUFFER_VIEW, "byteOffset", K_NONE, F_SIZE, WANT_ANY},
    {K_BUFFER_VIEW, "byteLength", K_NONE, F_SIZE, WANT_ANY},
    {K_BUFFER_VIEW, "byteStride", K_NONE, F_SIZE, WANT_ANY},
    {K_BUFFER_VIEW, "target", K_NONE, F_INDEX, WANT_ANY},
    {K_BUFFER, "byteLength", K_NONE, F_SIZE, WANT_ANY},
    {K_IMAGE, "bufferView", K_NONE, F_INDEX, WANT_ANY},
    {K_TEXTURE, "sampler", K_NONE, F_INDEX, WANT_ANY},
    {K_TEXTURE, "source", K_NONE, F_INDEX, WANT_ANY},
    {K_SAMPLER, "magFilter", K_NONE, F_INDEX, WANT_ANY},
    {K_SAMPLER, "minFilter", K_NONE, F_INDEX, WANT_ANY},
    {K_SAMPLER, "wrapS", K_NONE, F_INDEX, WANT_ANY},
    {K_SAMPLER, "wrapT", K_NONE, F_INDEX, WANT_ANY},
    {K_MATERIAL, "extras", K_NONE, F_NONE, WANT_ANY},
    {K_MATERIAL, "index", K_NONE, F_INDEX, WANT_ANY},
    {K_MATERIAL, "texCoord", K_NONE, F_INDEX, WANT_ANY},
    {K_MESH, "primitives", K_PRIMITIVE, F_NONE, WANT_ARRAY},
    {K_PRIMITIVE, "attributes", K_ATTRIBUTES, F_NONE, WANT_OBJECT},
    {K_PRIMITIVE, "targets", K_ATTRIBUTES, F_NONE, WANT_ARRAY},
    {K_PRIMITIVE, "indices", K_NONE, F_INDEX, WANT_ANY},
    {K_PRIMITIVE, "material", K_NONE, F_INDEX, WANT_ANY},
    {K_PRIMITIVE, "mode", K_NONE, F_INDEX, WANT_ANY},
    {K_NODE, "camera", K_NONE, F_INDEX, WANT_ANY},
    {K_NODE, "mesh", K_NONE, F_INDEX, WANT_ANY},
    {K_NODE, "skin", K_NONE, F_INDEX, WANT_ANY},
    {K_NODE, "children", K_INDEX_ARRAY, F_NONE, WANT_ARRAY},
    {K_NODE, "extensions", K_NODE_EXTENSIONS, F_NONE, WANT_OBJECT},
    {K_NODE_EXTENSIONS, "KHR_lights_punctual", K_NODE_LIGHT, F_NONE, WANT_OBJECT},
    {K_NODE_LIGHT, "light", K_NONE, F_INDEX, WANT_ANY},
    {K_SCENE, "nodes", K_INDEX_ARRAY, F_NONE, WANT_ARRAY},
    {K_SKIN, "inverseBindMatrices", K_NONE, F_INDEX, WANT_ANY},
    {K_SKIN, "skeleton", K_NONE, F_INDEX, WANT_ANY},
    {K_SKIN, "joints", K_INDEX_ARRAY, F_NONE, WANT_ARRAY},
    {K_ANIMATION, "channels", K_CHANNEL, F_NONE, WANT_ARRAY},
    {K_ANIMATION, "samplers", K_ANIMATION_SAMPLER, F_NONE, WANT_ARRAY},
    {K_CHANNEL, "sampler", K_NONE, F_INDEX, WANT_ANY},
    {K_CHANNEL, "target", K_CHANNEL_TARGET, F_NONE, WANT_OBJECT},
    {K_CHANNEL_TARGET, "node", K_NONE, F_INDEX, WANT_ANY},
    {K_ANIMATION_SAMPLER, "input", K_NONE, F_INDEX, WANT_ANY},
    {K_ANIMATION_SAMPLER, "output", K_NONE, F_INDEX, WANT_ANY},
    {K_CAMERA, "perspective", K_PERSPECTIVE, F_NONE, WANT_OBJECT},
    {K_PERSPECTIVE, "aspectRatio", K_NONE, F_POSITIVE, WANT_ANY},
};

/* Singular names of the top-level arrays, for messages ("node 3"). */
static const char *const k_objects[][2] = {
    {"accessors", "accessor"}, {"bufferViews", "bufferView"}, {"buffers", "buffer"},
    {"images", "image"},       {"textures", "texture"},       {"samplers", "sampler"},
    {"materials", "material"}, {"meshes", "mesh"},            {"nodes", "node"},
    {"scenes", "scene"},       {"skins", "skin"},             {"animations", "animation"},
    {"cameras", "camera"}};

#define KEY_MAX 64

typedef struct json_frame {
    char key[KEY_MAX]; /* decoded key, "" for an array element or a key too long to match */
    long index;        /* array element index, -1 for an object member */
} json_frame;

typedef struct json_edit {
    size_t at, len; /* the number token replaced */
    char text[24];  /* its plain integer form */
} json_edit;

typedef struct json_scan {
    const char *name;
    const uint8_t *s;
    size_t n, i;
    int stop;      /* malformed JSON (left to tinygltf) or an error found */
    gb_status st;
    json_frame path[GB_SCENE_MAX_JSON_DEPTH + 2];
    int depth;
    json_edit *edits;
    size_t num_edits, cap_edits;
    int warned_matrix_trs;
} json_scan;

static void skip_ws(json_scan *sc)
{
    while (sc->i < sc->n && (sc->s[sc->i] == ' ' || sc->s[sc->i] == '\t' || sc->s[sc->i] == '\n' ||
                             sc->s[sc->i] == '\r'))
        sc->i++;
}

static int hex_value(uint8_t c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

/* Scans a string at sc->i (on its opening quote). With key != NULL it is decoded there when it is
 * ASCII and shorter than KEY_MAX (JSON escapes included: "\u006de\u0073h" is "mesh"); otherwise
 * key is "" and matches no rule. */
static void scan_string(json_scan *sc, char *key)
{
    size_t k = 0;
    int ok = key != NULL;
    sc->i++;
    while (sc->i < sc->n && sc->s[sc->i] != '"') {
        uint8_t c = sc->s[sc->i++];
        if (c == '\\') {
            if (sc->i >= sc->n)
                break;
            c = sc->s[sc->i++];
            switch (c) {
            case 'b': c = '\b'; break;
            case 'f': c = '\f'; break;
            case 'n': c = '\n'; break;
            case 'r': c = '\r'; break;
            case 't': c = '\t'; break;
            case 'u': {
                int v = 0;
                for (int d = 0; d < 4; d++) {
                    int h = sc->i < sc->n ? hex_value(sc->s[sc->i]) : -1;
                    if (h < 0) {
                        sc->stop = 1;
                        return;
                    }
                    v = v * 16 + h;
                    sc->i++;
                }
                if (v == 0 || v >= 0x80)
                    ok = 0;
                c = (uint8_t)v;
                break;
            }
            default: break; /* '"', '\\', '/' stand for themselves */
            }
        } else if (c >= 0x80) {
            ok = 0;
        }
        if (ok && k + 1 < KEY_MAX)
            key[k++] = (char)c;
        else
            ok = 0;
    }
    if (sc->i >= sc->n) {
        sc->stop = 1;
        return;
    }
    sc->i++; /* closing quote */
    if (key)
        key[ok ? k : 0] = '\0';
}

/* "node 3: children[1]" for the value at the top of the path (the object of a top-level array
 * and the property path inside it), or "scene" for a property of the root. */
static void describe(const json_scan *sc, char *out, size_t size)
{
    size_t len = 0;
    int first = 1;
    out[0] = '\0';
    for (int d = 0; d < sc->depth && len < size; d++) {
        const json_frame *f = &sc->path[d];
        int w;
        if (d == 0 && sc->depth > 1 && sc->path[1].index >= 0) {
            const char *obj = NULL;
            for (size_t k = 0; k < sizeof k_objects / sizeof k_objects[0]; k++)
                if (!strcmp(f->key, k_objects[k][0]))
                    obj = k_objects[k][1];
            if (obj) {
                w = snprintf(out + len, size - len, "%s %ld%s", obj, sc->path[1].index,
                             sc->depth > 2 ? ": " : "");
                d = 1;
                first = 1;
                len += w > 0 ? (size_t)w : 0;
                continue;
            }
        }
        if (f->index >= 0)
            w = snprintf(out + len, size - len, "[%ld]", f->index);
        else
            w = snprintf(out + len, size - len, "%s%s", first ? "" : ".", f->key[0] ? f->key : "?");
        first = 0;
        len += w > 0 ? (size_t)w : 0;
    }
}

static void fail_value(json_scan *sc, const char *what, size_t at, size_t len)
{
    char where[256];
    describe(sc, where, sizeof where);
    int shown = len > 40 ? 40 : (int)len;
    sc->st = gb_errorf(GB_GLTF, "%s: %s %.*s%s %s", sc->name, where, shown, (const char *)sc->s + at,
                       len > 40 ? "..." : "", what);
    sc->stop = 1;
}

static void fail_type(json_scan *sc, const char *what)
{
    char where[256];
    describe(sc, where, sizeof where);
    sc->st = gb_errorf(GB_GLTF, "%s: %s %s", sc->name, where, what);
    sc->stop = 1;
}

/* The integer a JSON number token spells, as plain decimal digits in out (at most 20 of them).
 * Returns 1 for an integer, 0 for a non-zero fraction, -1 for a negative non-zero value, -2 for
 * a value of more than 20 digits; *plain says whether the token already is the plain form. The
 * token's digits (integer part, then fraction) are D, the decimal point sits after int_len of
 * them and the exponent moves it: the value's integer part has q = int_len - lz + exp digits,
 * lz being D's leading zeros, and every digit of D after those must be zero. */
static int number_integer(const uint8_t *t, size_t len, char out[24], int *plain)
{
    size_t i = 0, int_at, int_len, frac_at = 0, frac_len = 0;
    int neg = 0;
    long exp = 0;
    if (i < len && t[i] == '-')
        neg = 1, i++;
    int_at = i;
    while (i < len && t[i] >= '0' && t[i] <= '9')
        i++;
    int_len = i - int_at;
    if (i < len && t[i] == '.') {
        frac_at = ++i;
        while (i < len && t[i] >= '0' && t[i] <= '9')
            i++;
        frac_len = i - frac_at;
    }
    if (i < len && (t[i] == 'e' || t[i] == 'E')) {
        int eneg = 0;
        i++;
        if (i < len && (t[i] == '+' || t[i] == '-'))
            eneg = t[i++] == '-';
        for (; i < len && t[i] >= '0' && t[i] <= '9'; i++)
            if (exp < 1000000)
                exp = exp * 10 + (t[i] - '0');
        if (eneg)
            exp = -exp;
    }
    size_t nd = int_len + frac_len, lz = 0;
#define DIGIT(j) ((j) < int_len ? t[int_at + (j)] : t[frac_at + (j) - int_len])
    while (lz < nd && DIGIT(lz) == '0')
        lz++;
    if (lz == nd) {
        strcpy(out, "0");
    } else {
        long q = (long)int_len - (long)lz + exp;
        if (q > 20)
            return neg ? -1 : -2;
        if (q <= 0)
            return 0;
        for (size_t j = lz + (size_t)q; j < nd; j++)
            if (DIGIT(j) != '0')
                return 0;
        if (neg)
            return -1;
        for (long k = 0; k < q; k++)
            out[k] = lz + (size_t)k < nd ? (char)DIGIT(lz + (size_t)k) : '0';
        out[q] = '\0';
    }
#undef DIGIT
    *plain = strlen(out) == len && memcmp(out, t, len) == 0;
    return 1;
}

/* a <= b for plain decimal integers without leading zeros. */
static int decimal_le(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    return la != lb ? la < lb : strcmp(a, b) <= 0;
}

static void check_number(json_scan *sc, json_field f, size_t at, size_t len)
{
    const uint8_t *t = sc->s + at;
    if (f == F_POSITIVE) {
        char buf[64];
        if (len >= sizeof buf)
            return; /* a number this long is no aspect ratio tinygltf would misread */
        memcpy(buf, t, len);
        buf[len] = '\0';
        if (!(strtod(buf, NULL) > 0.0))
            fail_value(sc, "must be positive", at, len);
        return;
    }
    char v[24];
    int plain = 1;
    int r = number_integer(t, len, v, &plain);
    const char *max = f == F_INDEX ? "2147483647" : "18446744073709551615";
    if (r == 0) {
        fail_value(sc, "is not an integer", at, len);
    } else if (r == -1) {
        fail_value(sc, "is negative", at, len);
    } else if (r == -2 || !decimal_le(v, max)) {
        char what[96];
        snprintf(what, sizeof what, "is too large (at most %s)", max);
        fail_value(sc, what, at, len);
    } else if (!plain) {
        if (sc->num_edits == sc->cap_edits) {
            size_t cap = sc->cap_edits ? 2 * sc->cap_edits : 16;
            json_edit *e = gb_realloc(sc->edits, cap * sizeof *e);
            if (!e) {
                sc->st = gb_errorf(GB_NOMEM, "%s: out of memory", sc->name);
                sc->stop = 1;
                return;
            }
            sc->edits = e;
            sc->cap_edits = cap;
        }
        json_edit *e = &sc->edits[sc->num_edits++];
        e->at = at;
        e->len = len;
        snprintf(e->text, sizeof e->text, "%s", v);
    }
}

static void scan_value(json_scan *sc, json_kind kind, json_field field, int want);

/* After a member or an element: 1 on ',' (another one follows), 0 on the closing bracket, or
 * on malformed JSON (then sc->stop is set). */
static int scan_next(json_scan *sc, uint8_t close)
{
    skip_ws(sc);
    if (!sc->stop && sc->i < sc->n && (sc->s[sc->i] == ',' || sc->s[sc->i] == close))
        return sc->s[sc->i++] == ',';
    sc->stop = 1;
    return 0;
}

static const json_rule *rule_of(json_kind parent, const char *key)
{
    for (size_t r = 0; r < sizeof k_rules / sizeof k_rules[0]; r++)
        if (k_rules[r].parent == parent && !strcmp(k_rules[r].key, key))
            return &k_rules[r];
    return NULL;
}

static int push(json_scan *sc)
{
    if (sc->depth >= GB_SCENE_MAX_JSON_DEPTH + 1) {
        sc->stop = 1; /* deeper than precheck.c allows: not ours to judge */
        return 0;
    }
    sc->path[sc->depth].key[0] = '\0';
    sc->path[sc->depth].index = -1;
    sc->depth++;
    return 1;
}

/* Enters an object or array at its opening bracket: 1 when members or elements follow (a path
 * frame is pushed for them), 0 when it is empty (closed already) or too deep. */
static int scan_open(json_scan *sc, uint8_t close)
{
    sc->i++;
    skip_ws(sc);
    if (sc->i < sc->n && sc->s[sc->i] == close) {
        sc->i++;
        return 0;
    }
    return push(sc);
}

static void scan_object(json_scan *sc, json_kind kind)
{
    if (!scan_open(sc, '}'))
        return;
    json_frame *f = &sc->path[sc->depth - 1];
    int matrix = 0, trs = 0;
    while (!sc->stop) {
        skip_ws(sc);
        if (sc->i >= sc->n || sc->s[sc->i] != '"') {
            sc->stop = 1;
            break;
        }
        scan_string(sc, f->key);
        skip_ws(sc);
        if (sc->stop || sc->i >= sc->n || sc->s[sc->i] != ':') {
            sc->stop = 1;
            break;
        }
        sc->i++;
        if (kind == K_NODE) {
            matrix |= !strcmp(f->key, "matrix");
            trs |= !strcmp(f->key, "translation") || !strcmp(f->key, "rotation") ||
                   !strcmp(f->key, "scale");
        }
        json_kind child = K_NONE;
        json_field field = F_NONE;
        int want = WANT_ANY;
        if (kind == K_ATTRIBUTES) {
            field = F_INDEX;
        } else if (kind != K_NONE) {
            const json_rule *r = rule_of(kind, f->key);
            if (r) {
                child = r->child;
                field = r->field;
                want = r->want;
            } else if (kind == K_MATERIAL) {
                child = K_MATERIAL; /* textureInfo objects nest in materials and their extensions */
            }
        }
        scan_value(sc, child, field, want);
        if (!scan_next(sc, '}'))
            break;
    }
    if (matrix && trs && !sc->stop && !sc->warned_matrix_trs) {
        sc->warned_matrix_trs = 1;
        gb_warnf("%s: node %ld: has both matrix and translation/rotation/scale (glTF 2.0 allows "
                 "one or the other); the matrix is used", sc->name,
                 sc->depth >= 2 ? sc->path[sc->depth - 2].index : -1L);
    }
    sc->depth--;
}

static void scan_array(json_scan *sc, json_kind elem)
{
    if (!scan_open(sc, ']'))
        return;
    json_frame *f = &sc->path[sc->depth - 1];
    json_field field = elem == K_INDEX_ARRAY ? F_INDEX : F_NONE;
    json_kind child = elem == K_INDEX_ARRAY ? K_NONE : elem;
    for (long k = 0; !sc->stop; k++) {
        f->index = k;
        scan_value(sc, child, field, WANT_ANY);
        if (!scan_next(sc, ']'))
            break;
    }
    sc->depth--;
}

static void scan_value(json_scan *sc, json_kind kind, json_field field, int want)
{
    skip_ws(sc);
    if (sc->i >= sc->n) {
        sc->stop = 1;
        return;
    }
    uint8_t c = sc->s[sc->i];
    if ((want == WANT_ARRAY && c != '[') || (want == WANT_OBJECT && c != '{')) {
        /* Only for well-formed JSON values: otherwise tinygltf names the syntax error. */
        if (c == '[' || c == '{' || c == '"' || c == '-' || (c >= '0' && c <= '9') || c == 't' ||
            c == 'f' || c == 'n')
            fail_type(sc, want == WANT_ARRAY ? "is not an array" : "is not an object");
        else
            sc->stop = 1;
        return;
    }
    if (field == F_STRING && c != '"') {
        if (c == '{' || c == '[' || c == '-' || (c >= '0' && c <= '9') || c == 't' || c == 'f' ||
            c == 'n')
            fail_type(sc, "is not a string");
        else
            sc->stop = 1;
        return;
    }
    if (c == '{') {
        if (field != F_NONE)
            fail_type(sc, "is an object, not a number");
        else
            scan_object(sc, kind);
    } else if (c == '[') {
        if (field != F_NONE)
            fail_type(sc, "is an array, not a number");
        else
            scan_array(sc, kind);
    } else if (c == '"') {
        scan_string(sc, NULL);
        if (!sc->stop && field != F_NONE && field != F_STRING)
            fail_type(sc, "is a string, not a number");
    } else if (c == '-' || (c >= '0' && c <= '9')) {
        size_t at = sc->i;
        while (sc->i < sc->n && sc->s[sc->i] && strchr("+-.eE0123456789", sc->s[sc->i]))
            sc->i++;
        if (field != F_NONE)
            check_number(sc, field, at, sc->i - at);
    } else {
        static const char *const words[] = {"true", "false", "null"};
        for (int w = 0; w < 3; w++) {
            size_t l = strlen(words[w]);
            if (sc->n - sc->i >= l && !memcmp(sc->s + sc->i, words[w], l)) {
                sc->i += l;
                if (field != F_NONE)
                    fail_type(sc, w == 2 ? "is null, not a number" : "is a boolean, not a number");
                return;
            }
        }
        sc->stop = 1;
    }
}

gb_status gb_scene_check_raw_json(const char *name, const uint8_t *json, size_t len, char **fixed,
                                      size_t *fixed_len)
{
    *fixed = NULL;
    *fixed_len = 0;
    json_scan sc;
    memset(&sc, 0, sizeof sc);
    sc.name = name;
    sc.s = json;
    sc.n = len;
    skip_ws(&sc);
    if (sc.i < sc.n && json[sc.i] == '{')
        scan_value(&sc, K_ROOT, F_NONE, WANT_ANY);
    /* Malformed JSON (stopped without an error of ours) is tinygltf's to report, unchanged. */
    if (sc.st != GB_OK || sc.stop || sc.num_edits == 0) {
        gb_free(sc.edits);
        return sc.st;
    }
    /* Rewrite the integers written in another form (edits are in file order). */
    size_t out_len = len;
    for (size_t e = 0; e < sc.num_edits; e++)
        out_len = out_len - sc.edits[e].len + strlen(sc.edits[e].text);
    char *out = gb_malloc(out_len + 1);
    if (!out) {
        gb_free(sc.edits);
        return gb_errorf(GB_NOMEM, "%s: out of memory", name);
    }
    size_t from = 0, to = 0;
    for (size_t e = 0; e < sc.num_edits; e++) {
        size_t keep = sc.edits[e].at - from, l = strlen(sc.edits[e].text);
        memcpy(out + to, json + from, keep);
        to += keep;
        memcpy(out + to, sc.edits[e].text, l);
        to += l;
        from = sc.edits[e].at + sc.edits[e].len;
    }
    memcpy(out + to, json + from, len - from);
    out[out_len] = '\0';
    gb_free(sc.edits);
    *fixed = out;
    *fixed_len = out_len;
    return GB_OK;
}
