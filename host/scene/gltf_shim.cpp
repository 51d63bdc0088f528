// SPDX-License-Identifier: MIT
// The only C++ file of gbgi: loads glTF 2.0 (.gltf, .glb) with Debian's prebuilt tinygltf 2.7
// and flattens it into a gb_scene (host/scene/scene.h). Everything tinygltf cannot survive is
// checked before it is called (precheck.c); everything it does not check (accessor bounds, index
// ranges, non-finite values, camera and light parameters) is checked here, and each error names
// the file, the object and the index. No C++ exception leaves this file.
//
// Conventions (DESIGN §2): node -Z is forward and +Y up for cameras and lights; normals go to
// world space with the inverse transpose and are renormalised; a negative-determinant transform
// reverses the winding so the front face stays the counter-clockwise one; textures are decoded
// to linear float RGBA (baseColor and emissive through the exact sRGB curve, the others as
// stored), one gb_texture per (glTF texture, colour space) pair so that one image can serve
// as both sRGB and linear data.
//
// The default material (for primitives without one) is a white-ish dielectric like Blender's
// and pbrt's defaults: baseColor 0.8, metallic 0, roughness 1, specular 1, ior 1.5.
//
// KHR_lights_punctual intensity is read in the spec's photometric units, point and spot in
// candela and directional in lux, and divided by 683 lm/W (GB_LUMENS_PER_WATT, as Blender's
// importer and exporter do) into W/sr and W/m² (DESIGN §2). A file written in W/sr says so with
// scenes[scene].extras.light_units = "radiometric"; gb_scene_opts.light_units (gbgi render
// --light-units) overrides the file.
//
// Validation (every error is GB_GLTF and logged once as "<file>: <object> <index>: <what>"):
// - before tinygltf (precheck.c): GLB magic/version 2/length = file size/chunk 0 = JSON and
//   chunk 1 = BIN inside the file (an unpadded JSON chunk: a warning); JSON nesting <= 64
//   outside strings; at least 4 bytes;
// - on the raw JSON (raw_json.c): every integer of the schema (indices, enums, offsets,
//   lengths, counts) a non-negative integer tinygltf stores without wrapping (an index past
//   2^31, an offset past 2^64, a negative, fractional or non-numeric one is an error naming
//   object, index and property; 1.0 and 1e2 are rewritten as integers), aspectRatio > 0,
//   asset versions strings, a node's matrix with TRS (a warning);
// - asset: version "<major>.<minor>" with major 2 (a later 2.x: a warning), minVersion <= 2.0
//   and <= version; extensionsRequired inside extensionsUsed;
// - files: URIs resolve only inside the scene's folder ("../" or absolute: "URI escapes the
//   scene's folder"); missing/unreadable/empty buffer files name the buffer and its URI; a
//   buffer file whose size is not byteLength: "file has N bytes but byteLength is M";
// - images: decoded here with stb_image after checking an image bufferView against its buffer
//   (tinygltf does not); undecodable or zero-size images, missing image files; at most 2^25
//   texels per image and 2^26 in all;
// - extensions: extensionsRequired outside the supported set is an error naming it; other
//   unsupported extensionsUsed give one warning each;
// - accessors: index in range, not sparse, expected type (VEC3/VEC2/SCALAR), component type as
//   glTF allows for the attribute (KHR_mesh_quantization widens it), bufferView and buffer in
//   range, bufferView inside its buffer, byteStride >= element size and a multiple of the
//   component size, every element inside its bufferView (overflow-safe), byteOffset a multiple
//   of the component size (byteOffset + bufferView.byteOffset, and 4-byte alignment of vertex
//   attributes: one warning);
// - primitives: POSITION present, NORMAL/TEXCOORD_0/TEXCOORD_1/COLOR_0 counts equal POSITION's
//   (COLOR_0 VEC3 or VEC4, float or normalized unsigned byte/short), finite values, indices <
//   vertex count ("index I (element k) >= N vertices") and not the primitive restart value,
//   triangle lists a multiple of 3, strips and fans converted, points and lines skipped (one
//   warning), unknown modes, material index in range;
// - scenes: at least one, scene in range, roots in range, listed once and not children;
// - nodes: children in range, no cycles, depth <= 1000, <= 2^18 instances and <= 2^24
//   triangles/vertices after instancing (counted before any vertex is read), then a tree (one
//   parent per node, no cycle anywhere); matrix/TRS arrays of the right length and finite, a
//   matrix's last row 0 0 0 1 (shear or a zero column: one warning), a unit rotation
//   quaternion (else one warning, normalised), world coordinates within |1e7| (the voxel
//   keys of DESIGN §4 cannot represent more); a zero-determinant instance is skipped;
// - cameras: perspective only ("orthographic cameras are unsupported"), yfov in (0, pi),
//   aspectRatio > 0 when given, a non-singular node transform;
// - lights: known type, intensity and colour finite and >= 0 (colour × intensity <= 1e30 in the
//   file's units), spot angles 0 <= inner <= outer <= pi/2;
// - materials: finite factors (baseColor/metallic/roughness/specular/transmission/clearcoat
//   clamped to [0, 1], ior to >= 1), alphaMode OPAQUE/MASK/BLEND, alphaCutoff >= 0, texture
//   indices, image sources and samplers in range, texCoord >= 0 (beyond 1: a warning, TEXCOORD_0
//   read), KHR_texture_transform offset/scale 2 finite numbers, rotation finite;
// - scenes[scene or 0].extras width/height/max_depth: integers in [1, 65536]; light_units
//   "photometric" or "radiometric"; env (a map's file inside the scene's folder), env_color (3
//   numbers >= 0, not with env), env_strength (>= 0), env_rotate (degrees): the environment's
//   settings, which the caller turns into the light.
// validate.c then drops zero-area triangles (one warning), replaces zero-length normals by the
// face normal (one warning), fails an empty scene and warns when nothing emits.

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <new>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <sys/stat.h>

#include <tiny_gltf.h>
#include "stb_image.h"

extern "C" {
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
}
#include "scene/scene_internal.h"

namespace {

constexpr double kPi = 3.14159265358979323846;
// Largest emitted radiance or light intensity accepted: far inside float, whose products with
// throughputs and 1/pdf must not overflow.
constexpr double kMaxRadiance = 1e30;

// A growable array on gb_realloc, so that fault injection reaches the loader's own arrays.
template <typename T>
struct GbVec {
    T *p = nullptr;
    size_t n = 0, cap = 0;
    GbVec() = default;
    GbVec(const GbVec &) = delete;
    GbVec &operator=(const GbVec &) = delete;
    ~GbVec() { gb_free(p); }
    void reserve(size_t c)
    {
        if (c <= cap)
            return;
        size_t nc = cap ? cap : 64;
        while (nc < c) {
            if (nc > SIZE_MAX / 4 / sizeof(T))
                throw std::bad_alloc();
            nc *= 2;
        }
        T *q = static_cast<T *>(gb_realloc(p, nc * sizeof(T)));
        if (!q)
            throw std::bad_alloc();
        p = q;
        cap = nc;
    }
    void push(const T &v)
    {
        if (n == cap)
            reserve(n + 1);
        p[n++] = v;
    }
    T *release()
    {
        T *q = p;
        p = nullptr;
        n = cap = 0;
        return q;
    }
};

// A loader error already logged: carries the status out of nested helpers.
struct LoadError {
    gb_status st;
};

[[noreturn]] void fail(gb_status st) { throw LoadError{st}; }

struct FsFailure {
    std::string rel, reason;
};

struct Ctx {
    const char *name = nullptr;
    std::string base;   // folder that relative URIs resolve against; empty: no external files
    tinygltf::Model *model = nullptr;
    std::vector<FsFailure> fs_fail;
    std::string last_rel;  // last file tinygltf asked for, relative to base
    std::string image_err; // set by the image loader
    bool quantization = false;
    gb_light_units light_units = GB_LIGHT_UNITS_PHOTOMETRIC; // resolved: never GB_LIGHT_UNITS_FILE
    size_t texels = 0;       // decoded images so far, against GB_SCENE_MAX_TEXELS
    size_t float_texels = 0; // float textures so far, against 2 × GB_SCENE_MAX_TEXELS
    // output
    GbVec<float> pos, nrm, uv;
    // TEXCOORD_1 and COLOR_0 exist once a primitive has them: the vertices before it are then
    // given the defaults (0, and opaque white).
    GbVec<float> uv1, col;
    bool has_uv1 = false, has_col = false;
    GbVec<uint32_t> idx, tri_mat;
    GbVec<gb_material> mats;
    GbVec<gb_tex_map> maps;  // GB_TEX_SLOTS per material
    GbVec<gb_texture> texs;
    GbVec<gb_light> lights;
    std::vector<std::pair<int, gb_camera>> cams;  // (node, camera) for sorting by node
    std::map<std::pair<int, int>, int> tex_slot;
    int default_mat = -1;
    std::vector<char> on_path;
    size_t instances = 0;
    size_t skipped_prims = 0;
    // Primitives often share one vertex set (POSITION, NORMAL, TEXCOORD_0/1, COLOR_0) with
    // index lists of their own (the suite's 100k-triangle mesh: 552 primitives over one
    // 52k-vertex POSITION accessor): its values are checked once, and its transformed vertices
    // pushed once per node, at vert_base (with the node's matrix, compared on reuse).
    std::set<std::array<int, 5>> checked_sets;
    std::map<std::array<int, 6>, std::pair<std::array<double, 16>, uint32_t>> vert_base;
    bool warned_skin = false, warned_targets = false, warned_texcoord = false;
    bool warned_ext_tex = false, warned_coat_normal = false;
    bool warned_align = false, warned_shear = false, warned_quat = false;
    ~Ctx()
    {
        for (size_t i = 0; i < texs.n; i++)
            gb_free(texs.p[i].rgba);
    }
};

// ---- file access for tinygltf: only inside the scene's folder ---------------------------------

std::string rel_of(const Ctx &c, const std::string &abs, bool *inside)
{
    std::string prefix = c.base;
    if (!prefix.empty() && prefix.back() != '/')
        prefix += '/';
    *inside = !c.base.empty() && abs.compare(0, prefix.size(), prefix) == 0;
    return *inside ? abs.substr(prefix.size()) : abs;
}

bool escapes(const std::string &rel)
{
    if (rel.empty() || rel[0] == '/')
        return true;
    size_t start = 0;
    while (start <= rel.size()) {
        size_t end = rel.find('/', start);
        if (end == std::string::npos)
            end = rel.size();
        if (rel.compare(start, end - start, "..") == 0 && end - start == 2)
            return true;
        start = end + 1;
    }
    return false;
}

void record(Ctx &c, const std::string &rel, const std::string &reason)
{
    c.fs_fail.push_back({rel, reason});
}

bool fs_exists(const std::string &abs, void *user)
{
    Ctx &c = *static_cast<Ctx *>(user);
    bool inside;
    std::string rel = rel_of(c, abs, &inside);
    if (!inside)
        return false;  // tinygltf also searches ".": never look outside the scene's folder
    c.last_rel = rel;
    if (rel.empty()) {
        record(c, rel, "no uri (only the first buffer of a GLB may omit it)");
        return false;
    }
    if (escapes(rel)) {
        record(c, rel, "URI escapes the scene's folder");
        return false;
    }
    struct stat sb;
    if (stat(abs.c_str(), &sb) != 0) {
        record(c, rel, std::string("cannot open: ") + strerror(errno));
        return false;
    }
    if (!S_ISREG(sb.st_mode)) {
        record(c, rel, "cannot open: not a regular file");
        return false;
    }
    return true;
}

std::string fs_expand(const std::string &p, void *) { return p; }

bool fs_read(std::vector<unsigned char> *out, std::string *err, const std::string &abs, void *user)
{
    Ctx &c = *static_cast<Ctx *>(user);
    bool inside;
    std::string rel = rel_of(c, abs, &inside);
    c.last_rel = rel;
    if (!inside || escapes(rel)) {
        record(c, rel, "URI escapes the scene's folder");
        return false;
    }
    FILE *f = fopen(abs.c_str(), "rb");
    if (!f) {
        record(c, rel, std::string("cannot open: ") + strerror(errno));
        if (err)
            *err += "cannot open";
        return false;
    }
    long len = -1;
    if (fseek(f, 0, SEEK_END) == 0)
        len = ftell(f);
    bool ok = len >= 0 && fseek(f, 0, SEEK_SET) == 0;
    if (ok && len == 0) {
        record(c, rel, "file is empty");
        fclose(f);
        return false;
    }
    if (ok) {
        out->resize(static_cast<size_t>(len));
        ok = fread(out->data(), 1, out->size(), f) == out->size();
    }
    fclose(f);
    if (!ok) {
        record(c, rel, "read error");
        return false;
    }
    return true;
}

bool fs_write(std::string *, const std::string &, const std::vector<unsigned char> &, void *)
{
    return false;
}

// ---- image decoding (replaces tinygltf's loader so bufferView ranges are checked first) -------

bool load_image(tinygltf::Image *image, const int idx, std::string *err, std::string *,
                int, int, const unsigned char *bytes, int size, void *user)
{
    Ctx &c = *static_cast<Ctx *>(user);
    char msg[512];
    auto bad = [&](void) {
        c.image_err = msg;
        if (err)
            *err += msg;
        return false;
    };
    if (image->bufferView >= 0) {
        const tinygltf::Model &m = *c.model;
        const tinygltf::BufferView &v = m.bufferViews[size_t(image->bufferView)];
        const tinygltf::Buffer &b = m.buffers[size_t(v.buffer)];
        if (v.byteOffset > b.data.size() || v.byteLength > b.data.size() - v.byteOffset) {
            snprintf(msg, sizeof msg,
                     "image %d: bufferView %d (bytes %zu..%zu) lies past the end of buffer %d "
                     "(%zu bytes)",
                     idx, image->bufferView, v.byteOffset, v.byteOffset + v.byteLength, v.buffer,
                     b.data.size());
            return bad();
        }
        if (v.byteLength > INT32_MAX) {
            snprintf(msg, sizeof msg, "image %d: bufferView %d larger than 2 GiB", idx,
                     image->bufferView);
            return bad();
        }
        size = int(v.byteLength);
    }
    if (size <= 0) {
        snprintf(msg, sizeof msg, "image %d: no image data", idx);
        return bad();
    }
    int w = 0, h = 0, comp = 0;
    if (!stbi_info_from_memory(bytes, size, &w, &h, &comp)) {
        snprintf(msg, sizeof msg, "image %d: cannot decode (%s)", idx, stbi_failure_reason());
        return bad();
    }
    if (w <= 0 || h <= 0) {
        snprintf(msg, sizeof msg, "image %d: zero size (%d x %d)", idx, w, h);
        return bad();
    }
    // Texel budgets (see GB_SCENE_MAX_TEXELS): a tiny PNG can claim a huge image.
    size_t texels = size_t(w) * size_t(h);
    if (texels > GB_SCENE_MAX_IMAGE_TEXELS || c.texels + texels > GB_SCENE_MAX_TEXELS) {
        snprintf(msg, sizeof msg, "image %d: %d x %d is too large (limits: %zu texels per image, "
                 "%zu in all)", idx, w, h, size_t(GB_SCENE_MAX_IMAGE_TEXELS),
                 size_t(GB_SCENE_MAX_TEXELS));
        return bad();
    }
    c.texels += texels;
    int is16 = stbi_is_16_bit_from_memory(bytes, size);
    void *px = is16 ? static_cast<void *>(stbi_load_16_from_memory(bytes, size, &w, &h, &comp, 4))
                    : static_cast<void *>(stbi_load_from_memory(bytes, size, &w, &h, &comp, 4));
    if (!px) {
        snprintf(msg, sizeof msg, "image %d: cannot decode (%s)", idx, stbi_failure_reason());
        return bad();
    }
    size_t nbytes = size_t(w) * size_t(h) * 4 * (is16 ? 2 : 1);
    try {
        image->image.assign(static_cast<unsigned char *>(px),
                            static_cast<unsigned char *>(px) + nbytes);
    } catch (...) {
        stbi_image_free(px);
        throw;
    }
    stbi_image_free(px);
    image->width = w;
    image->height = h;
    image->component = 4;
    image->bits = is16 ? 16 : 8;
    image->pixel_type = is16 ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT
                             : TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    return true;
}

// ---- helpers ---------------------------------------------------------------------------------

// tinygltf's message on one line: its lines joined with "; ", at most 400 characters.
std::string one_line(const std::string &s)
{
    std::string r;
    size_t start = 0;
    while (start < s.size()) {
        size_t end = s.find('\n', start);
        if (end == std::string::npos)
            end = s.size();
        std::string line = s.substr(start, end - start);
        while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
            line.pop_back();
        if (!line.empty())
            r += (r.empty() ? "" : "; ") + line;
        start = end + 1;
    }
    return r.size() > 400 ? r.substr(0, 400) + "..." : r;
}

const char *comp_name(int ct)
{
    switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT: return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    default: return "unknown";
    }
}

const char *type_name(int t)
{
    switch (t) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown";
    }
}

double read_comp(const uint8_t *p, int ct, bool norm)
{
    switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v;
        memcpy(&v, p, 1);
        return norm ? std::fmax(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return norm ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        memcpy(&v, p, 2);
        return norm ? std::fmax(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        memcpy(&v, p, 2);
        return norm ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        memcpy(&v, p, 4);
        return v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float v;
        memcpy(&v, p, 4);
        return v;
    }
    default: return 0.0;
    }
}

// A validated view of one accessor's elements.
struct Acc {
    const uint8_t *base = nullptr; // NULL: no bufferView, all zeros (glTF)
    size_t stride = 0, count = 0;
    int ct = 0, ncomp = 0;
    bool norm = false;
    double get(size_t i, int k) const
    {
        if (!base)
            return 0.0;
        return read_comp(base + i * stride + size_t(k) * size_t(tinygltf::GetComponentSizeInBytes(
                                                               uint32_t(ct))),
                         ct, norm);
    }
};

enum Sem { SEM_POSITION, SEM_NORMAL, SEM_TEXCOORD, SEM_COLOR, SEM_INDICES };

bool comp_allowed(const Ctx &c, Sem sem, int ct, bool norm)
{
    using namespace tinygltf;
    const bool f = ct == TINYGLTF_COMPONENT_TYPE_FLOAT;
    const bool b = ct == TINYGLTF_COMPONENT_TYPE_BYTE;
    const bool ub = ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    const bool s = ct == TINYGLTF_COMPONENT_TYPE_SHORT;
    const bool us = ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    switch (sem) {
    case SEM_POSITION: return f || (c.quantization && (b || ub || s || us));
    case SEM_NORMAL: return f || (c.quantization && norm && (b || s));
    case SEM_TEXCOORD:
        return f || (norm && (ub || us)) || (c.quantization && (b || ub || s || us));
    case SEM_COLOR: return f || (norm && (ub || us));
    case SEM_INDICES:
        return !norm && (ub || us || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
    }
    return false;
}

Acc get_accessor(Ctx &c, int ai, const std::string &who, const char *what, Sem sem, int want_type)
{
    const tinygltf::Model &m = *c.model;
    const char *n = c.name;
    if (ai < 0 || size_t(ai) >= m.accessors.size())
        fail(gb_errorf(GB_GLTF, "%s: %s: %s accessor %d does not exist (%zu accessors)", n,
                       who.c_str(), what, ai, m.accessors.size()));
    const tinygltf::Accessor &a = m.accessors[size_t(ai)];
    if (a.sparse.isSparse)
        fail(gb_errorf(GB_GLTF, "%s: %s: %s accessor %d: sparse accessors are not supported", n,
                       who.c_str(), what, ai));
    if (a.type != want_type)
        fail(gb_errorf(GB_GLTF, "%s: %s: %s accessor %d has type %s, expected %s", n,
                       who.c_str(), what, ai, type_name(a.type), type_name(want_type)));
    if (!comp_allowed(c, sem, a.componentType, a.normalized))
        fail(gb_errorf(GB_GLTF,
                       "%s: %s: %s accessor %d: component type %s%s is not allowed here", n,
                       who.c_str(), what, ai, comp_name(a.componentType),
                       a.normalized ? " (normalized)" : ""));
    Acc r;
    r.ct = a.componentType;
    r.ncomp = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    r.norm = a.normalized;
    r.count = a.count;
    // Vertex and index counts must fit the 32-bit indices of gb_scene.
    if (a.count > 0xFFFFFFF0u)
        fail(gb_errorf(GB_GLTF, "%s: %s: %s accessor %d: count %zu is too large", n,
                       who.c_str(), what, ai, a.count));
    if (a.bufferView < 0 || a.count == 0) {
        // glTF: an accessor without bufferView reads as zeros. Its count costs no file bytes,
        // so it is bounded like the whole scene.
        if (a.count > GB_SCENE_MAX_TRIANGLES)
            fail(gb_errorf(GB_GLTF, "%s: %s: %s accessor %d: count %zu without a bufferView is "
                           "too large", n, who.c_str(), what, ai, a.count));
        return r;
    }
    if (size_t(a.bufferView) >= m.bufferViews.size())
        fail(gb_errorf(GB_GLTF, "%s: %s: %s accessor %d: bufferView %d does not exist", n,
                       who.c_str(), what, ai, a.bufferView));
    const tinygltf::BufferView &v = m.bufferViews[size_t(a.bufferView)];
    if (v.buffer < 0 || size_t(v.buffer) >= m.buffers.size())
        fail(gb_errorf(GB_GLTF, "%s: bufferView %d: buffer %d does not exist", n, a.bufferView,
                       v.buffer));
    const tinygltf::Buffer &b = m.buffers[size_t(v.buffer)];
    if (v.byteOffset > b.data.size() || v.byteLength > b.data.size() - v.byteOffset)
        fail(gb_errorf(GB_GLTF,
                       "%s: bufferView %d: bytes %zu..%zu lie past the end of buffer %d (%zu "
                       "bytes)",
                       n, a.bufferView, v.byteOffset, v.byteOffset + v.byteLength, v.buffer,
                       b.data.size()));
    size_t csize = size_t(tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType)));
    size_t elem = csize * size_t(r.ncomp);
    size_t stride = v.byteStride ? v.byteStride : elem;
    if (v.byteStride && (v.byteStride < elem || v.byteStride % csize != 0))
        fail(gb_errorf(GB_GLTF,
                       "%s: %s: %s accessor %d: bad byteStride %zu of bufferView %d (element "
                       "size %zu)",
                       n, who.c_str(), what, ai, v.byteStride, a.bufferView, elem));
    if (a.count > 0) {
        // Last byte read, computed without overflow.
        size_t cm1 = a.count - 1;
        bool over = a.byteOffset > v.byteLength ||
                    (stride != 0 && cm1 > (SIZE_MAX - elem - a.byteOffset) / stride);
        size_t end = over ? SIZE_MAX : a.byteOffset + cm1 * stride + elem;
        if (over || end > v.byteLength)
            fail(gb_errorf(GB_GLTF,
                           "%s: %s: %s accessor %d: %zu elements from byte %zu need %s%zu bytes, "
                           "past the end of bufferView %d (%zu bytes)",
                           n, who.c_str(), what, ai, a.count, a.byteOffset,
                           over ? "more than " : "", end, a.bufferView, v.byteLength));
    }
    // glTF 2.0 §3.6.2.4: accessor.byteOffset, and accessor.byteOffset + bufferView.byteOffset,
    // must be multiples of the component size. The first is an error: three.js builds a typed
    // array at that offset and fails (RangeError). The second is a warning, as is the rule that
    // vertex attributes be 4-byte aligned (byteOffset and byteStride multiples of 4): three.js
    // copies the bufferView out of its buffer first and Blender's importer unpacks bytes, so
    // both read such files, and so does this loader (every component is read with memcpy).
    if (a.byteOffset % csize != 0)
        fail(gb_errorf(GB_GLTF,
                       "%s: %s: %s accessor %d: byteOffset %zu is not a multiple of the component "
                       "size %zu",
                       n, who.c_str(), what, ai, a.byteOffset, csize));
    if ((v.byteOffset % csize + a.byteOffset % csize) % csize != 0 && !c.warned_align) {
        c.warned_align = true;
        gb_warnf("%s: %s: %s accessor %d: bufferView %d byteOffset %zu + accessor byteOffset %zu "
                 "is not a multiple of the component size %zu (glTF 2.0 requires it; read anyway)",
                 n, who.c_str(), what, ai, a.bufferView, v.byteOffset, a.byteOffset, csize);
    }
    if (sem != SEM_INDICES && (a.byteOffset % 4 != 0 || v.byteStride % 4 != 0) &&
        !c.warned_align) {
        c.warned_align = true;
        gb_warnf("%s: %s: %s accessor %d: byteOffset %zu or byteStride %zu of bufferView %d is "
                 "not a multiple of 4 (glTF 2.0 aligns vertex attributes to 4 bytes; read anyway)",
                 n, who.c_str(), what, ai, a.byteOffset, v.byteStride, a.bufferView);
    }
    r.base = b.data.data() + v.byteOffset + a.byteOffset;
    r.stride = stride;
    return r;
}

// Column-major 4x4 matrices in double.
struct Mat {
    double m[16];
};

Mat mul(const Mat &a, const Mat &b)
{
    Mat r;
    for (int c = 0; c < 4; c++)
        for (int rr = 0; rr < 4; rr++) {
            double s = 0.0;
            for (int k = 0; k < 4; k++)
                s += a.m[k * 4 + rr] * b.m[c * 4 + k];
            r.m[c * 4 + rr] = s;
        }
    return r;
}

Mat identity()
{
    Mat r{};
    r.m[0] = r.m[5] = r.m[10] = r.m[15] = 1.0;
    return r;
}

Mat node_local(Ctx &c, int ni)
{
    const tinygltf::Node &nd = c.model->nodes[size_t(ni)];
    const char *n = c.name;
    auto chk = [&](const std::vector<double> &v, size_t want, const char *what) {
        if (!v.empty() && v.size() != want)
            fail(gb_errorf(GB_GLTF, "%s: node %d: %s has %zu elements, expected %zu", n, ni, what,
                           v.size(), want));
        for (double x : v)
            if (!std::isfinite(x))
                fail(gb_errorf(GB_GLTF, "%s: node %d: %s is not finite", n, ni, what));
    };
    chk(nd.matrix, 16, "matrix");
    chk(nd.translation, 3, "translation");
    chk(nd.rotation, 4, "rotation");
    chk(nd.scale, 3, "scale");
    Mat r = identity();
    if (!nd.matrix.empty()) {
        for (int i = 0; i < 16; i++)
            r.m[i] = nd.matrix[size_t(i)];
        return r;
    }
    double t[3] = {0, 0, 0}, s[3] = {1, 1, 1}, q[4] = {0, 0, 0, 1};
    for (int i = 0; i < 3 && !nd.translation.empty(); i++)
        t[i] = nd.translation[size_t(i)];
    for (int i = 0; i < 3 && !nd.scale.empty(); i++)
        s[i] = nd.scale[size_t(i)];
    if (!nd.rotation.empty()) {
        double l = 0.0;
        for (int i = 0; i < 4; i++) {
            q[i] = nd.rotation[size_t(i)];
            l += q[i] * q[i];
        }
        if (!(l > 1e-12))
            fail(gb_errorf(GB_GLTF, "%s: node %d: rotation quaternion has zero length", n, ni));
        l = std::sqrt(l);
        // §3.5.3: the quaternion must be unit. A warning: three.js and Blender read others (the
        // glTF-Validator allows 5e-4 of float rounding), and dividing by the length keeps the
        // rotation the file meant.
        if (std::fabs(l - 1.0) > 5e-4 && !c.warned_quat) {
            c.warned_quat = true;
            gb_warnf("%s: node %d: rotation quaternion has length %g, not 1; normalised", n, ni, l);
        }
        for (double &x : q)
            x /= l;
    }
    double x = q[0], y = q[1], z = q[2], w = q[3];
    double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w),
                   2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                   2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)};
    for (int col = 0; col < 3; col++)
        for (int row = 0; row < 3; row++)
            r.m[col * 4 + row] = R[col * 3 + row] * s[col];
    r.m[12] = t[0];
    r.m[13] = t[1];
    r.m[14] = t[2];
    return r;
}

double det3(const Mat &a)
{
    const double *m = a.m;
    return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) +
           m[8] * (m[1] * m[6] - m[5] * m[2]);
}

// Cofactor matrix of the upper 3x3 (= det · inverse transpose), row-major N[row*3+col].
void cofactor(const Mat &a, double N[9])
{
    auto e = [&](int row, int col) { return a.m[col * 4 + row]; };
    N[0] = e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1);
    N[1] = e(1, 2) * e(2, 0) - e(1, 0) * e(2, 2);
    N[2] = e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0);
    N[3] = e(0, 2) * e(2, 1) - e(0, 1) * e(2, 2);
    N[4] = e(0, 0) * e(2, 2) - e(0, 2) * e(2, 0);
    N[5] = e(0, 1) * e(2, 0) - e(0, 0) * e(2, 1);
    N[6] = e(0, 1) * e(1, 2) - e(0, 2) * e(1, 1);
    N[7] = e(0, 2) * e(1, 0) - e(0, 0) * e(1, 2);
    N[8] = e(0, 0) * e(1, 1) - e(0, 1) * e(1, 0);
}

void check_vertex_room(Ctx &c, size_t add_vertices, size_t add_tris)
{
    if (c.pos.n / 3 + add_vertices > GB_SCENE_MAX_VERTICES ||
        c.idx.n / 3 + add_tris > GB_SCENE_MAX_TRIANGLES)
        fail(gb_errorf(GB_GLTF,
                       "%s: scene too large: more than %u vertices or %u triangles after "
                       "instancing",
                       c.name, unsigned(GB_SCENE_MAX_VERTICES), unsigned(GB_SCENE_MAX_TRIANGLES)));
}

void push_position(Ctx &c, const Mat &M, const double p[3], const std::string &who, size_t i,
                   int ni)
{
    for (int r = 0; r < 3; r++) {
        double v = M.m[r] * p[0] + M.m[4 + r] * p[1] + M.m[8 + r] * p[2] + M.m[12 + r];
        if (!std::isfinite(v) || std::fabs(v) > double(GB_SCENE_MAX_COORD))
            fail(gb_errorf(GB_GLTF,
                           "%s: node %d %s: vertex %zu: world coordinate %g is beyond %g "
                           "(outside the range the voxel keys can represent)",
                           c.name, ni, who.c_str(), i, v, double(GB_SCENE_MAX_COORD)));
        c.pos.push(float(v));
    }
}

void flatten_primitive(Ctx &c, int mi, int pi, int ni, const Mat &M)
{
    const tinygltf::Primitive &pr = c.model->meshes[size_t(mi)].primitives[size_t(pi)];
    const char *n = c.name;
    char whob[64];
    snprintf(whob, sizeof whob, "mesh %d primitive %d", mi, pi);
    const std::string who = whob;
    int mode = pr.mode < 0 ? TINYGLTF_MODE_TRIANGLES : pr.mode;
    if (mode <= TINYGLTF_MODE_LINE_STRIP) {
        c.skipped_prims++;
        return;
    }
    if (mode > TINYGLTF_MODE_TRIANGLE_FAN)
        fail(gb_errorf(GB_GLTF, "%s: %s: mode %d is not a glTF primitive mode", n, whob, mode));
    if (!pr.targets.empty() && !c.warned_targets) {
        c.warned_targets = true;
        gb_warnf("%s: %s: morph targets are ignored (base geometry used)", n, whob);
    }
    auto attr = [&](const char *s) {
        auto it = pr.attributes.find(s);
        return it == pr.attributes.end() ? -1 : it->second;
    };
    int a_pos = attr("POSITION"), a_nrm = attr("NORMAL"), a_uv = attr("TEXCOORD_0");
    int a_uv1 = attr("TEXCOORD_1"), a_col = attr("COLOR_0");
    if (a_pos < 0)
        fail(gb_errorf(GB_GLTF, "%s: %s: no POSITION attribute", n, whob));
    Acc P = get_accessor(c, a_pos, who, "POSITION", SEM_POSITION, TINYGLTF_TYPE_VEC3);
    size_t nv = P.count;
    Acc N, T;
    if (a_nrm >= 0) {
        N = get_accessor(c, a_nrm, who, "NORMAL", SEM_NORMAL, TINYGLTF_TYPE_VEC3);
        if (N.count != nv)
            fail(gb_errorf(GB_GLTF, "%s: %s: NORMAL has %zu elements but POSITION has %zu", n,
                           whob, N.count, nv));
    }
    if (a_uv >= 0) {
        T = get_accessor(c, a_uv, who, "TEXCOORD_0", SEM_TEXCOORD, TINYGLTF_TYPE_VEC2);
        if (T.count != nv)
            fail(gb_errorf(GB_GLTF, "%s: %s: TEXCOORD_0 has %zu elements but POSITION has %zu",
                           n, whob, T.count, nv));
    }
    Acc T1, Col;
    if (a_uv1 >= 0) {
        T1 = get_accessor(c, a_uv1, who, "TEXCOORD_1", SEM_TEXCOORD, TINYGLTF_TYPE_VEC2);
        if (T1.count != nv)
            fail(gb_errorf(GB_GLTF, "%s: %s: TEXCOORD_1 has %zu elements but POSITION has %zu",
                           n, whob, T1.count, nv));
    }
    if (a_col >= 0) {
        // VEC3 or VEC4 (glTF); anything else is reported as not VEC3 by get_accessor.
        int type = size_t(a_col) < c.model->accessors.size() &&
                           c.model->accessors[size_t(a_col)].type == TINYGLTF_TYPE_VEC4
                       ? TINYGLTF_TYPE_VEC4
                       : TINYGLTF_TYPE_VEC3;
        Col = get_accessor(c, a_col, who, "COLOR_0", SEM_COLOR, type);
        if (Col.count != nv)
            fail(gb_errorf(GB_GLTF, "%s: %s: COLOR_0 has %zu elements but POSITION has %zu", n,
                           whob, Col.count, nv));
    }
    // Raw values must be finite (the element index is only known here), once per vertex set.
    const std::array<int, 5> set_key = {a_pos, a_nrm, a_uv, a_uv1, a_col};
    const bool checked = c.checked_sets.count(set_key) != 0;
    for (size_t i = 0; i < nv && !checked; i++)
        for (int k = 0; k < 3; k++) {
            if (!std::isfinite(P.get(i, k)))
                fail(gb_errorf(GB_GLTF, "%s: %s: POSITION element %zu is not finite (NaN or Inf)",
                               n, whob, i));
            if (a_nrm >= 0 && !std::isfinite(N.get(i, k)))
                fail(gb_errorf(GB_GLTF, "%s: %s: NORMAL element %zu is not finite (NaN or Inf)",
                               n, whob, i));
            if (a_uv >= 0 && k < 2 && !std::isfinite(T.get(i, k)))
                fail(gb_errorf(GB_GLTF,
                               "%s: %s: TEXCOORD_0 element %zu is not finite (NaN or Inf)", n,
                               whob, i));
            if (a_uv1 >= 0 && k < 2 && !std::isfinite(T1.get(i, k)))
                fail(gb_errorf(GB_GLTF,
                               "%s: %s: TEXCOORD_1 element %zu is not finite (NaN or Inf)", n,
                               whob, i));
            if (a_col >= 0 && (!std::isfinite(Col.get(i, k)) ||
                               (k == 2 && Col.ncomp == 4 && !std::isfinite(Col.get(i, 3)))))
                fail(gb_errorf(GB_GLTF, "%s: %s: COLOR_0 element %zu is not finite (NaN or Inf)",
                               n, whob, i));
        }
    c.checked_sets.insert(set_key);
    // Index list (local vertex numbers).
    std::vector<uint32_t> list;
    size_t ni_count = nv;
    Acc I;
    if (pr.indices >= 0) {
        I = get_accessor(c, pr.indices, who, "indices", SEM_INDICES, TINYGLTF_TYPE_SCALAR);
        ni_count = I.count;
    }
    auto index_at = [&](size_t k) -> uint32_t {
        if (pr.indices < 0)
            return uint32_t(k);
        double v = I.get(k, 0);
        // glTF 2.0 §3.7.2.1: indices must not hold the largest value of their type, the
        // primitive restart index of WebGL 2 (three.js would break the triangle there).
        double restart = I.ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 255.0
                         : I.ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 65535.0
                                                                          : 4294967295.0;
        if (v == restart)
            fail(gb_errorf(GB_GLTF, "%s: %s: index %.0f (element %zu) is the primitive restart "
                           "value of %s, which glTF forbids", n, whob, v, k, comp_name(I.ct)));
        if (v >= double(nv))
            fail(gb_errorf(GB_GLTF, "%s: %s: index %.0f (element %zu) >= %zu vertices", n, whob,
                           v, k, nv));
        return uint32_t(v);
    };
    if (mode == TINYGLTF_MODE_TRIANGLES) {
        if (ni_count % 3 != 0)
            fail(gb_errorf(GB_GLTF, "%s: %s: %zu %s is not a multiple of 3", n, whob, ni_count,
                           pr.indices >= 0 ? "indices" : "vertices (no indices)"));
        list.reserve(ni_count);
        for (size_t k = 0; k < ni_count; k++)
            list.push_back(index_at(k));
    } else if (ni_count >= 3) {
        std::vector<uint32_t> v(ni_count);
        for (size_t k = 0; k < ni_count; k++)
            v[k] = index_at(k);
        list.reserve(3 * (ni_count - 2));
        for (size_t k = 0; k + 2 < ni_count; k++) {
            uint32_t a, b, d;
            if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {  // glTF: keep the first triangle's winding
                a = v[k];
                b = v[k + 1 + (k & 1)];
                d = v[k + 2 - (k & 1)];
            } else {
                a = v[0];
                b = v[k + 1];
                d = v[k + 2];
            }
            list.push_back(a);
            list.push_back(b);
            list.push_back(d);
        }
    }
    size_t ntri = list.size() / 3;
    // Material.
    uint32_t mat;
    if (pr.material >= 0) {
        if (size_t(pr.material) >= c.model->materials.size())
            fail(gb_errorf(GB_GLTF, "%s: %s: material %d does not exist (%zu materials)", n, whob,
                           pr.material, c.model->materials.size()));
        mat = uint32_t(pr.material);
    } else {
        if (c.default_mat < 0) {
            gb_material d{};
            d.base_color[0] = d.base_color[1] = d.base_color[2] = 0.8f;
            d.metallic = 0.0f;
            d.roughness = 1.0f;
            d.specular_color[0] = d.specular_color[1] = d.specular_color[2] = 1.0f;
            d.specular = 1.0f;
            d.ior = 1.5f;
            d.base_color_tex = d.metal_rough_tex = d.emissive_tex = d.normal_tex = -1;
            d.normal_scale = 1.0f;
            d.base_alpha = 1.0f;
            d.alpha_cutoff = 0.5f;
            d.clearcoat_tex = d.clearcoat_rough_tex = -1;
            c.default_mat = int(c.mats.n);
            c.mats.push(d);
            for (int k = 0; k < GB_TEX_SLOTS; k++)
                c.maps.push(gb_tex_map{});
        }
        mat = uint32_t(c.default_mat);
    }
    double det = det3(M);
    if (det == 0.0 || !std::isfinite(det))
        return;  // a zero scale hides the instance: every triangle would be degenerate
    double C[9];
    cofactor(M, C);
    double sgn = det < 0.0 ? -1.0 : 1.0;
    bool flip = det < 0.0;
    // The first primitive with TEXCOORD_1 or COLOR_0 gives every vertex so far the defaults.
    size_t nv_before = c.pos.n / 3;
    if (a_uv1 >= 0 && !c.has_uv1) {
        c.has_uv1 = true;
        c.uv1.reserve(2 * nv_before);
        for (size_t i = 0; i < 2 * nv_before; i++)
            c.uv1.push(0.0f);
    }
    if (a_col >= 0 && !c.has_col) {
        c.has_col = true;
        c.col.reserve(4 * nv_before);
        for (size_t i = 0; i < 4 * nv_before; i++)
            c.col.push(1.0f);
    }
    // TEXCOORD_1 and COLOR_0 of local vertex i (defaults when this primitive has none).
    auto push_extra = [&](size_t i) {
        if (c.has_uv1) {
            c.uv1.push(a_uv1 >= 0 ? float(T1.get(i, 0)) : 0.0f);
            c.uv1.push(a_uv1 >= 0 ? float(T1.get(i, 1)) : 0.0f);
        }
        if (c.has_col)
            for (int k = 0; k < 4; k++)
                c.col.push(a_col < 0 || (k == 3 && Col.ncomp == 3) ? 1.0f : float(Col.get(i, k)));
    };
    if (a_nrm >= 0) {
        // Shared vertices: pushed once per (vertex set, node).
        const std::array<int, 6> vkey = {a_pos, a_nrm, a_uv, a_uv1, a_col, ni};
        std::array<double, 16> mkey;
        std::copy(M.m, M.m + 16, mkey.begin());
        auto found = c.vert_base.find(vkey);
        bool reuse = found != c.vert_base.end() && found->second.first == mkey;
        check_vertex_room(c, reuse ? 0 : nv, ntri);
        uint32_t base = reuse ? found->second.second : uint32_t(c.pos.n / 3);
        if (!reuse)
            c.vert_base[vkey] = std::make_pair(mkey, base);
        for (size_t i = 0; i < nv && !reuse; i++) {
            double p[3] = {P.get(i, 0), P.get(i, 1), P.get(i, 2)};
            push_position(c, M, p, who, i, ni);
            double q[3] = {N.get(i, 0), N.get(i, 1), N.get(i, 2)}, w[3];
            for (int r = 0; r < 3; r++)
                w[r] = sgn * (C[r * 3 + 0] * q[0] + C[r * 3 + 1] * q[1] + C[r * 3 + 2] * q[2]);
            double l = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            for (int r = 0; r < 3; r++)  // zero length stays zero: validate.c replaces it
                c.nrm.push(l > 0.0 && std::isfinite(l) ? float(w[r] / l) : 0.0f);
            c.uv.push(a_uv >= 0 ? float(T.get(i, 0)) : 0.0f);
            c.uv.push(a_uv >= 0 ? float(T.get(i, 1)) : 0.0f);
            push_extra(i);
        }
        for (size_t t = 0; t < ntri; t++) {
            uint32_t a = list[3 * t], b = list[3 * t + 1], d = list[3 * t + 2];
            if (flip)
                std::swap(b, d);
            c.idx.push(base + a);
            c.idx.push(base + b);
            c.idx.push(base + d);
            c.tri_mat.push(mat);
        }
    } else {
        // No NORMAL: flat shading, so every triangle gets its own three vertices.
        check_vertex_room(c, 3 * ntri, ntri);
        for (size_t t = 0; t < ntri; t++) {
            uint32_t v3[3] = {list[3 * t], list[3 * t + 1], list[3 * t + 2]};
            if (flip)
                std::swap(v3[1], v3[2]);
            uint32_t base = uint32_t(c.pos.n / 3);
            for (int k = 0; k < 3; k++) {
                double p[3] = {P.get(v3[k], 0), P.get(v3[k], 1), P.get(v3[k], 2)};
                push_position(c, M, p, who, v3[k], ni);
                c.uv.push(a_uv >= 0 ? float(T.get(v3[k], 0)) : 0.0f);
                c.uv.push(a_uv >= 0 ? float(T.get(v3[k], 1)) : 0.0f);
                push_extra(v3[k]);
            }
            const float *p0 = c.pos.p + 3 * size_t(base), *p1 = p0 + 3, *p2 = p0 + 6;
            double e1[3], e2[3], fn[3];
            for (int k = 0; k < 3; k++) {
                e1[k] = double(p1[k]) - p0[k];
                e2[k] = double(p2[k]) - p0[k];
            }
            fn[0] = e1[1] * e2[2] - e1[2] * e2[1];
            fn[1] = e1[2] * e2[0] - e1[0] * e2[2];
            fn[2] = e1[0] * e2[1] - e1[1] * e2[0];
            double l = std::sqrt(fn[0] * fn[0] + fn[1] * fn[1] + fn[2] * fn[2]);
            for (int k = 0; k < 3; k++)
                for (int r = 0; r < 3; r++)
                    c.nrm.push(l > 0.0 && std::isfinite(l) ? float(fn[r] / l) : 0.0f);
            for (int k = 0; k < 3; k++)
                c.idx.push(base + uint32_t(k));
            c.tri_mat.push(mat);
        }
    }
}

void add_camera(Ctx &c, int ni, const Mat &M)
{
    const tinygltf::Node &nd = c.model->nodes[size_t(ni)];
    const char *n = c.name;
    if (size_t(nd.camera) >= c.model->cameras.size())
        fail(gb_errorf(GB_GLTF, "%s: node %d: camera %d does not exist", n, ni, nd.camera));
    const tinygltf::Camera &cam = c.model->cameras[size_t(nd.camera)];
    if (cam.type == "orthographic")
        fail(gb_errorf(GB_GLTF, "%s: camera %d (node %d): orthographic cameras are unsupported",
                       n, nd.camera, ni));
    if (cam.type != "perspective")
        fail(gb_errorf(GB_GLTF, "%s: camera %d (node %d): unknown camera type \"%s\"", n,
                       nd.camera, ni, cam.type.c_str()));
    double yfov = cam.perspective.yfov, aspect = cam.perspective.aspectRatio;
    if (!(yfov > 0.0 && yfov < kPi))
        fail(gb_errorf(GB_GLTF, "%s: camera %d (node %d): yfov %g must be in (0, pi)", n,
                       nd.camera, ni, yfov));
    if (!(aspect >= 0.0 && std::isfinite(aspect)))
        fail(gb_errorf(GB_GLTF, "%s: camera %d (node %d): aspectRatio %g must be positive", n,
                       nd.camera, ni, aspect));
    gb_camera g{};
    double f[3] = {-M.m[8], -M.m[9], -M.m[10]}, u[3] = {M.m[4], M.m[5], M.m[6]};
    double fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if (!(fl > 0.0) || !std::isfinite(fl))
        fail(gb_errorf(GB_GLTF, "%s: camera %d (node %d): singular transform", n, nd.camera, ni));
    for (double &x : f)
        x /= fl;
    double d = u[0] * f[0] + u[1] * f[1] + u[2] * f[2];
    for (int k = 0; k < 3; k++)
        u[k] -= d * f[k];
    double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    if (!(ul > 1e-12 * fl) || !std::isfinite(ul))
        fail(gb_errorf(GB_GLTF, "%s: camera %d (node %d): singular transform", n, nd.camera, ni));
    for (double &x : u)
        x /= ul;
    double r[3] = {f[1] * u[2] - f[2] * u[1], f[2] * u[0] - f[0] * u[2],
                   f[0] * u[1] - f[1] * u[0]};
    for (int k = 0; k < 3; k++) {
        g.origin[k] = float(M.m[12 + k]);
        g.forward[k] = float(f[k]);
        g.up[k] = float(u[k]);
        g.right[k] = float(r[k]);
    }
    g.yfov = float(yfov);
    g.aspect = float(aspect);
    c.cams.emplace_back(ni, g);
}

double num(const tinygltf::Value &o, const char *key, double def, const std::string &who,
           const Ctx &c)
{
    if (!o.IsObject() || !o.Has(key))
        return def;
    const tinygltf::Value &v = o.Get(key);
    if (!v.IsNumber())
        fail(gb_errorf(GB_GLTF, "%s: %s: %s is not a number", c.name, who.c_str(), key));
    double d = v.GetNumberAsDouble();
    if (!std::isfinite(d))
        fail(gb_errorf(GB_GLTF, "%s: %s: %s is not finite", c.name, who.c_str(), key));
    return d;
}

void add_light(Ctx &c, int ni, const Mat &M)
{
    const tinygltf::Node &nd = c.model->nodes[size_t(ni)];
    auto it = nd.extensions.find("KHR_lights_punctual");
    if (it == nd.extensions.end() || !it->second.IsObject())
        return;
    const char *n = c.name;
    const tinygltf::Value &lv = it->second.Get("light");
    if (!lv.IsInt())
        fail(gb_errorf(GB_GLTF, "%s: node %d: KHR_lights_punctual.light is not an index", n, ni));
    int li = lv.GetNumberAsInt();
    if (li < 0 || size_t(li) >= c.model->lights.size())
        fail(gb_errorf(GB_GLTF, "%s: node %d: light %d does not exist (%zu lights)", n, ni, li,
                       c.model->lights.size()));
    const tinygltf::Light &L = c.model->lights[size_t(li)];
    gb_light g{};
    if (L.type == "point")
        g.type = GB_LIGHT_POINT;
    else if (L.type == "spot")
        g.type = GB_LIGHT_SPOT;
    else if (L.type == "directional")
        g.type = GB_LIGHT_DIRECTIONAL;
    else
        fail(gb_errorf(GB_GLTF, "%s: light %d (node %d): unknown type \"%s\"", n, li, ni,
                       L.type.c_str()));
    if (!(L.intensity >= 0.0 && std::isfinite(L.intensity)))
        fail(gb_errorf(GB_GLTF, "%s: light %d (node %d): intensity %g is negative or not finite",
                       n, li, ni, L.intensity));
    double col[3] = {1, 1, 1};
    if (!L.color.empty() && L.color.size() != 3)
        fail(gb_errorf(GB_GLTF, "%s: light %d (node %d): color has %zu elements, expected 3", n,
                       li, ni, L.color.size()));
    for (size_t k = 0; k < L.color.size(); k++) {
        col[k] = L.color[k];
        if (!(col[k] >= 0.0 && std::isfinite(col[k])))
            fail(gb_errorf(GB_GLTF, "%s: light %d (node %d): color %g is negative or not finite",
                           n, li, ni, col[k]));
    }
    // KHR_lights_punctual gives candela (point, spot) and lux (directional); 683 lm/W makes
    // them W/sr and W/m² (DESIGN §2). The bound applies to the file's number, in either unit.
    const double per_unit = c.light_units == GB_LIGHT_UNITS_RADIOMETRIC ? 1.0 : GB_LUMENS_PER_WATT;
    for (int k = 0; k < 3; k++) {
        if (!(col[k] * L.intensity <= kMaxRadiance))
            fail(gb_errorf(GB_GLTF, "%s: light %d (node %d): intensity × color %g is beyond %g", n, li, ni,
                           col[k] * L.intensity, kMaxRadiance));
        g.intensity[k] = float(col[k] * L.intensity / per_unit);
        g.position[k] = float(M.m[12 + k]);
    }
    double d[3] = {-M.m[8], -M.m[9], -M.m[10]};
    double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (g.type != GB_LIGHT_POINT && (!(dl > 0.0) || !std::isfinite(dl)))
        fail(gb_errorf(GB_GLTF, "%s: light %d (node %d): singular transform", n, li, ni));
    for (int k = 0; k < 3; k++)
        g.direction[k] = dl > 0.0 ? float(d[k] / dl) : (k == 2 ? -1.0f : 0.0f);
    if (g.type == GB_LIGHT_SPOT) {
        double in = L.spot.innerConeAngle, out = L.spot.outerConeAngle;
        // glTF: 0 <= inner < outer <= pi/2. inner == outer (a hard edge, as Blender exports
        // with blend 0) is accepted.
        if (!(in >= 0.0 && out > 0.0 && in <= out && out <= kPi / 2 + 1e-6))
            fail(gb_errorf(GB_GLTF,
                           "%s: light %d (node %d): spot cone angles inner %g, outer %g must "
                           "satisfy 0 <= inner <= outer <= pi/2",
                           n, li, ni, in, out));
        g.inner_cone_cos = float(std::cos(in));
        g.outer_cone_cos = float(std::cos(std::fmin(out, kPi / 2)));
    }
    c.lights.push(g);
}

// Node instances beyond this are a hostile or broken hierarchy (shared subtrees multiply).
constexpr size_t kMaxInstances = size_t(1) << 18;

// Triangles, vertices and instances below one node, counted through the hierarchy with every
// shared subtree counted once per parent (doubles: a DAG can reach 2^1000).
struct Count {
    double tris = 0.0, verts = 0.0, inst = 0.0;
};

Count count_node(Ctx &c, int ni, int depth, std::vector<char> &state, std::vector<Count> &memo)
{
    const tinygltf::Model &m = *c.model;
    const char *n = c.name;
    if (state[size_t(ni)] == 2)
        return memo[size_t(ni)];
    if (state[size_t(ni)] == 1)
        fail(gb_errorf(GB_GLTF, "%s: node %d: cycle in the node hierarchy", n, ni));
    // The flattening pass recurses as deep: bound the stack for both.
    if (depth > 1000)
        fail(gb_errorf(GB_GLTF, "%s: node %d: node hierarchy deeper than 1000", n, ni));
    state[size_t(ni)] = 1;
    const tinygltf::Node &nd = m.nodes[size_t(ni)];
    Count k;
    k.inst = 1.0;
    if (nd.mesh >= 0 && size_t(nd.mesh) < m.meshes.size()) {
        for (const tinygltf::Primitive &pr : m.meshes[size_t(nd.mesh)].primitives) {
            auto count_of = [&](int ai) {
                if (ai < 0 || size_t(ai) >= m.accessors.size())
                    return 0.0;
                return double(m.accessors[size_t(ai)].count);
            };
            auto pos = pr.attributes.find("POSITION");
            double nv = pos == pr.attributes.end() ? 0.0 : count_of(pos->second);
            double ni_count = pr.indices >= 0 ? count_of(pr.indices) : nv;
            int mode = pr.mode < 0 ? TINYGLTF_MODE_TRIANGLES : pr.mode;
            double t = mode == TINYGLTF_MODE_TRIANGLES ? std::floor(ni_count / 3.0)
                       : mode > TINYGLTF_MODE_TRIANGLES && ni_count >= 3.0 ? ni_count - 2.0
                                                                          : 0.0;
            k.tris += t;
            k.verts += pr.attributes.count("NORMAL") ? nv : 3.0 * t;
        }
    }
    for (int ch : nd.children) {
        if (ch < 0 || size_t(ch) >= m.nodes.size())
            fail(gb_errorf(GB_GLTF, "%s: node %d: child %d does not exist (%zu nodes)", n, ni, ch,
                           m.nodes.size()));
        Count kc = count_node(c, ch, depth + 1, state, memo);
        k.tris += kc.tris;
        k.verts += kc.verts;
        k.inst += kc.inst;
    }
    state[size_t(ni)] = 2;
    memo[size_t(ni)] = k;
    return k;
}

void visit(Ctx &c, int ni, const Mat &parent, int depth)
{
    const char *n = c.name;
    if (c.on_path[size_t(ni)])
        fail(gb_errorf(GB_GLTF, "%s: node %d: cycle in the node hierarchy", n, ni));
    // Depth and instance limits keep hostile hierarchies (long chains, shared subtrees that
    // multiply) from exhausting the stack or memory.
    if (depth > 1000)
        fail(gb_errorf(GB_GLTF, "%s: node %d: node hierarchy deeper than 1000", n, ni));
    if (++c.instances > kMaxInstances)  // counted before (count_node); kept as a backstop
        fail(gb_errorf(GB_GLTF, "%s: more than %zu node instances", n, kMaxInstances));
    const tinygltf::Node &nd = c.model->nodes[size_t(ni)];
    Mat M = mul(parent, node_local(c, ni));
    c.on_path[size_t(ni)] = 1;
    if (nd.skin >= 0 && !c.warned_skin) {
        c.warned_skin = true;
        gb_warnf("%s: node %d: skinning is ignored (bind pose used)", n, ni);
    }
    if (nd.mesh >= 0) {
        if (size_t(nd.mesh) >= c.model->meshes.size())
            fail(gb_errorf(GB_GLTF, "%s: node %d: mesh %d does not exist (%zu meshes)", n, ni,
                           nd.mesh, c.model->meshes.size()));
        const tinygltf::Mesh &mesh = c.model->meshes[size_t(nd.mesh)];
        for (size_t p = 0; p < mesh.primitives.size(); p++)
            flatten_primitive(c, nd.mesh, int(p), ni, M);
    }
    if (nd.camera >= 0)
        add_camera(c, ni, M);
    add_light(c, ni, M);
    for (int ch : nd.children) {
        if (ch < 0 || size_t(ch) >= c.model->nodes.size())
            fail(gb_errorf(GB_GLTF, "%s: node %d: child %d does not exist (%zu nodes)", n, ni, ch,
                           c.model->nodes.size()));
        visit(c, ch, M, depth + 1);
    }
    c.on_path[size_t(ni)] = 0;
}

// ---- materials and textures ------------------------------------------------------------------

int texture_slot(Ctx &c, int ti, int srgb, const std::string &who, const char *what)
{
    const tinygltf::Model &m = *c.model;
    const char *n = c.name;
    if (ti < 0)
        return -1;
    if (size_t(ti) >= m.textures.size())
        fail(gb_errorf(GB_GLTF, "%s: %s: %s texture %d does not exist (%zu textures)", n,
                       who.c_str(), what, ti, m.textures.size()));
    auto key = std::make_pair(ti, srgb);
    auto found = c.tex_slot.find(key);
    if (found != c.tex_slot.end())
        return found->second;
    const tinygltf::Texture &t = m.textures[size_t(ti)];
    if (t.source < 0 || size_t(t.source) >= m.images.size())
        fail(gb_errorf(GB_GLTF, "%s: texture %d: image source %d does not exist", n, ti,
                       t.source));
    const tinygltf::Image &img = m.images[size_t(t.source)];
    if (img.image.empty() || img.width <= 0 || img.height <= 0) {
        std::string reason = "missing or unreadable image file";
        for (const FsFailure &f : c.fs_fail)
            if (!img.uri.empty() && (f.rel == img.uri || f.rel.find(img.uri) != std::string::npos ||
                                     img.uri.find(f.rel) != std::string::npos))
                reason = f.reason;
        fail(gb_errorf(GB_GLTF, "%s: image %d (\"%s\"): %s", n, t.source, img.uri.c_str(),
                       reason.c_str()));
    }
    if (size_t(img.width) * size_t(img.height) * 4 * size_t(img.bits / 8) != img.image.size())
        fail(gb_errorf(GB_GLTF, "%s: image %d: decoded size mismatch", n, t.source));
    gb_texture g{};
    g.wrap_s = g.wrap_t = GB_WRAP_REPEAT;
    if (t.sampler >= 0) {
        if (size_t(t.sampler) >= m.samplers.size())
            fail(gb_errorf(GB_GLTF, "%s: texture %d: sampler %d does not exist", n, ti,
                           t.sampler));
        const tinygltf::Sampler &s = m.samplers[size_t(t.sampler)];
        auto wrap = [&](int w, const char *axis) -> uint32_t {
            switch (w) {
            case TINYGLTF_TEXTURE_WRAP_REPEAT: return GB_WRAP_REPEAT;
            case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return GB_WRAP_CLAMP;
            case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return GB_WRAP_MIRROR;
            default:
                fail(gb_errorf(GB_GLTF, "%s: sampler %d: %s %d is not a glTF wrap mode", n,
                               t.sampler, axis, w));
            }
        };
        g.wrap_s = wrap(s.wrapS, "wrapS");
        g.wrap_t = wrap(s.wrapT, "wrapT");
        g.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ? 1u : 0u;
    }
    // Several textures (and both colour spaces) may share one image: bound the float copies.
    size_t texels = size_t(img.width) * size_t(img.height);
    if (c.float_texels + texels > 2 * GB_SCENE_MAX_TEXELS)
        fail(gb_errorf(GB_GLTF, "%s: texture %d: decoded textures exceed %zu texels in all", n,
                       ti, 2 * GB_SCENE_MAX_TEXELS));
    c.float_texels += texels;
    if (gb_scene_texture_decode(img.image.data(), img.width, img.height, img.bits, srgb, &g))
        fail(gb_errorf(GB_NOMEM, "%s: image %d: out of memory decoding %d x %d", n, t.source,
                       img.width, img.height));
    try {
        c.texs.push(g);
    } catch (...) {
        gb_free(g.rgba);
        throw;
    }
    int slot = int(c.texs.n - 1);
    c.tex_slot[key] = slot;
    return slot;
}

float clamp01(double v) { return float(v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v); }

// Two finite numbers of a KHR_texture_transform array (offset, scale), or def when absent.
void vec2_of(const Ctx &c, const tinygltf::Value &xf, const char *key, const double def[2],
             double out[2], const std::string &who, const char *what)
{
    out[0] = def[0];
    out[1] = def[1];
    if (!xf.Has(key))
        return;
    const tinygltf::Value &a = xf.Get(key);
    bool ok = a.IsArray() && a.ArrayLen() == 2;
    for (int k = 0; ok && k < 2; k++) {
        ok = a.Get(k).IsNumber() && std::isfinite(a.Get(k).GetNumberAsDouble());
        if (ok)
            out[k] = a.Get(k).GetNumberAsDouble();
    }
    if (!ok)
        fail(gb_errorf(GB_GLTF, "%s: %s: %s: KHR_texture_transform.%s is not 2 finite numbers",
                       c.name, who.c_str(), what, key));
}

// How one textureInfo maps points to texture coordinates (gb_tex_map): its texCoord, and the
// KHR_texture_transform in its extensions (xf, or NULL), whose texCoord overrides the other.
// UV sets beyond TEXCOORD_1 are not loaded: such a reference reads TEXCOORD_0 (one warning).
gb_tex_map tex_map_of(Ctx &c, int texcoord, const tinygltf::Value *xf, const std::string &who,
                      const char *what)
{
    gb_tex_map map{};
    if (xf && xf->IsObject()) {
        static const double zero[2] = {0.0, 0.0}, one[2] = {1.0, 1.0};
        double off[2], scl[2];
        vec2_of(c, *xf, "offset", zero, off, who, what);
        vec2_of(c, *xf, "scale", one, scl, who, what);
        double rot = num(*xf, "rotation", 0.0, who + ": " + what + ": KHR_texture_transform", c);
        gb_tex_map_transform(&map, float(off[0]), float(off[1]), float(rot), float(scl[0]),
                             float(scl[1]));
        if (xf->Has("texCoord")) {
            const tinygltf::Value &t = xf->Get("texCoord");
            if (!t.IsInt() || t.GetNumberAsInt() < 0)
                fail(gb_errorf(GB_GLTF, "%s: %s: %s: KHR_texture_transform.texCoord is not an "
                               "index", c.name, who.c_str(), what));
            texcoord = t.GetNumberAsInt();
        }
    }
    if (texcoord < 0)
        fail(gb_errorf(GB_GLTF, "%s: %s: %s: texCoord %d is negative", c.name, who.c_str(), what,
                       texcoord));
    if (texcoord > 1) {
        if (!c.warned_texcoord) {
            c.warned_texcoord = true;
            gb_warnf("%s: %s: %s uses TEXCOORD_%d; gbgi reads TEXCOORD_0 and TEXCOORD_1 only "
                     "(TEXCOORD_0 used)", c.name, who.c_str(), what, texcoord);
        }
        texcoord = 0;
    }
    map.texcoord = uint32_t(texcoord);
    return map;
}

const tinygltf::Value *texture_transform(const tinygltf::ExtensionMap &ext)
{
    auto it = ext.find("KHR_texture_transform");
    return it == ext.end() ? nullptr : &it->second;
}

// A textureInfo inside an extension object (ext.key, e.g. KHR_materials_clearcoat's): its
// texture slot (-1 when absent) and mapping.
int ext_texture(Ctx &c, const tinygltf::Value &ext, const char *key, int srgb, const std::string &who,
                gb_tex_map *map)
{
    *map = gb_tex_map{};
    if (!ext.Has(key))
        return -1;
    const tinygltf::Value &ti = ext.Get(key);
    if (!ti.IsObject() || !ti.Has("index") || !ti.Get("index").IsInt())
        fail(gb_errorf(GB_GLTF, "%s: %s: %s has no texture index", c.name, who.c_str(), key));
    int texcoord = 0;
    if (ti.Has("texCoord")) {
        if (!ti.Get("texCoord").IsInt())
            fail(gb_errorf(GB_GLTF, "%s: %s: %s.texCoord is not an index", c.name, who.c_str(),
                           key));
        texcoord = ti.Get("texCoord").GetNumberAsInt();
    }
    const tinygltf::Value *xf = nullptr;
    if (ti.Has("extensions") && ti.Get("extensions").Has("KHR_texture_transform"))
        xf = &ti.Get("extensions").Get("KHR_texture_transform");
    *map = tex_map_of(c, texcoord, xf, who, key);
    return texture_slot(c, ti.Get("index").GetNumberAsInt(), srgb, who, key);
}

void warn_ext_texture(Ctx &c, const tinygltf::Value &ext, const char *const *keys, int mi,
                      const char *ename)
{
    if (c.warned_ext_tex || !ext.IsObject())
        return;
    for (int k = 0; keys[k]; k++)
        if (ext.Has(keys[k])) {
            c.warned_ext_tex = true;
            gb_warnf("%s: material %d: %s.%s is not supported and is ignored", c.name, mi, ename,
                     keys[k]);
            return;
        }
}

void convert_material(Ctx &c, int mi)
{
    const tinygltf::Material &mt = c.model->materials[size_t(mi)];
    const char *n = c.name;
    char whob[48];
    snprintf(whob, sizeof whob, "material %d", mi);
    const std::string who = whob;
    const tinygltf::PbrMetallicRoughness &pbr = mt.pbrMetallicRoughness;
    gb_material g{};
    auto finite = [&](double v, const char *what) {
        if (!std::isfinite(v))
            fail(gb_errorf(GB_GLTF, "%s: %s: %s is not finite", n, whob, what));
        return v;
    };
    if (pbr.baseColorFactor.size() != 4)
        fail(gb_errorf(GB_GLTF, "%s: %s: baseColorFactor has %zu elements, expected 4", n, whob,
                       pbr.baseColorFactor.size()));
    for (int k = 0; k < 3; k++)
        g.base_color[k] = clamp01(finite(pbr.baseColorFactor[size_t(k)], "baseColorFactor"));
    g.metallic = clamp01(finite(pbr.metallicFactor, "metallicFactor"));
    g.roughness = clamp01(finite(pbr.roughnessFactor, "roughnessFactor"));
    double strength = 1.0;
    auto ext = [&](const char *name) -> const tinygltf::Value * {
        auto it = mt.extensions.find(name);
        return it == mt.extensions.end() || !it->second.IsObject() ? nullptr : &it->second;
    };
    if (const tinygltf::Value *e = ext("KHR_materials_emissive_strength")) {
        strength = num(*e, "emissiveStrength", 1.0, who, c);
        if (strength < 0.0)
            fail(gb_errorf(GB_GLTF, "%s: %s: emissiveStrength %g is negative", n, whob, strength));
    }
    if (!mt.emissiveFactor.empty() && mt.emissiveFactor.size() != 3)
        fail(gb_errorf(GB_GLTF, "%s: %s: emissiveFactor has %zu elements, expected 3", n, whob,
                       mt.emissiveFactor.size()));
    // emissiveFactor is [0,1] in the spec; values above 1 from loose exporters are kept (the
    // radiance they mean is unambiguous), negative ones are clamped to 0.
    for (size_t k = 0; k < 3 && k < mt.emissiveFactor.size(); k++) {
        double e = finite(mt.emissiveFactor[k], "emissiveFactor");
        double le = (e < 0.0 ? 0.0 : e) * strength;
        // Radiance must stay far inside float (throughputs and pdfs multiply it): a finite
        // double such as emissiveStrength 5e105 would become inf (found by the fuzzer).
        if (!(le <= kMaxRadiance))
            fail(gb_errorf(GB_GLTF, "%s: %s: emissive radiance %g (emissiveFactor × emissiveStrength) is "
                                    "beyond %g",
                           n, whob, le, kMaxRadiance));
        g.emissive[k] = float(le);
    }
    g.base_alpha = clamp01(finite(pbr.baseColorFactor[3], "baseColorFactor"));
    if (mt.alphaMode == "OPAQUE")
        g.alpha_mode = GB_ALPHA_OPAQUE;
    else if (mt.alphaMode == "MASK")
        g.alpha_mode = GB_ALPHA_MASK;
    else if (mt.alphaMode == "BLEND")
        g.alpha_mode = GB_ALPHA_BLEND;
    else
        fail(gb_errorf(GB_GLTF, "%s: %s: alphaMode \"%s\" is not OPAQUE, MASK or BLEND", n, whob,
                       mt.alphaMode.c_str()));
    if (!(finite(mt.alphaCutoff, "alphaCutoff") >= 0.0))
        fail(gb_errorf(GB_GLTF, "%s: %s: alphaCutoff %g is negative", n, whob, mt.alphaCutoff));
    g.alpha_cutoff = float(mt.alphaCutoff);
    g.specular = 1.0f;
    g.specular_color[0] = g.specular_color[1] = g.specular_color[2] = 1.0f;
    if (const tinygltf::Value *e = ext("KHR_materials_specular")) {
        g.specular = clamp01(num(*e, "specularFactor", 1.0, who, c));
        if (e->Has("specularColorFactor")) {
            const tinygltf::Value &a = e->Get("specularColorFactor");
            if (!a.IsArray() || a.ArrayLen() != 3)
                fail(gb_errorf(GB_GLTF, "%s: %s: specularColorFactor is not 3 numbers", n, whob));
            for (int k = 0; k < 3; k++) {
                const tinygltf::Value &x = a.Get(k);
                if (!x.IsNumber() || !std::isfinite(x.GetNumberAsDouble()) ||
                    x.GetNumberAsDouble() < 0.0)
                    fail(gb_errorf(GB_GLTF, "%s: %s: specularColorFactor is not 3 finite numbers "
                                   ">= 0", n, whob));
                g.specular_color[k] = float(x.GetNumberAsDouble());
            }
        }
        static const char *const keys[] = {"specularTexture", "specularColorTexture", nullptr};
        warn_ext_texture(c, *e, keys, mi, "KHR_materials_specular");
    }
    if (const tinygltf::Value *e = ext("KHR_materials_transmission")) {
        g.transmission = clamp01(num(*e, "transmissionFactor", 0.0, who, c));
        static const char *const keys[] = {"transmissionTexture", nullptr};
        warn_ext_texture(c, *e, keys, mi, "KHR_materials_transmission");
    }
    g.ior = 1.5f;
    if (const tinygltf::Value *e = ext("KHR_materials_ior")) {
        double ior = num(*e, "ior", 1.5, who, c);
        // The extension allows 0 as a special case and requires >= 1 otherwise; values below 1
        // are clamped to 1 (a dielectric that does not refract).
        g.ior = float(ior < 1.0 ? 1.0 : ior);
    }
    if (const tinygltf::Value *e = ext("KHR_materials_volume")) {
        g.flags |= GB_MAT_VOLUME;
        static const char *const keys[] = {"thicknessTexture", "attenuationDistance",
                                           "attenuationColor", nullptr};
        warn_ext_texture(c, *e, keys, mi, "KHR_materials_volume");
    }
    if (mt.doubleSided)
        g.flags |= GB_MAT_DOUBLE_SIDED;
    gb_tex_map map[GB_TEX_SLOTS] = {};
    g.base_color_tex = texture_slot(c, pbr.baseColorTexture.index, 1, who, "baseColorTexture");
    g.metal_rough_tex = texture_slot(c, pbr.metallicRoughnessTexture.index, 0, who,
                                     "metallicRoughnessTexture");
    g.emissive_tex = texture_slot(c, mt.emissiveTexture.index, 1, who, "emissiveTexture");
    g.normal_tex = texture_slot(c, mt.normalTexture.index, 0, who, "normalTexture");
    if (g.base_color_tex >= 0)
        map[GB_TEX_BASE_COLOR] =
            tex_map_of(c, pbr.baseColorTexture.texCoord,
                       texture_transform(pbr.baseColorTexture.extensions), who, "baseColorTexture");
    if (g.metal_rough_tex >= 0)
        map[GB_TEX_METAL_ROUGH] =
            tex_map_of(c, pbr.metallicRoughnessTexture.texCoord,
                       texture_transform(pbr.metallicRoughnessTexture.extensions), who,
                       "metallicRoughnessTexture");
    if (g.emissive_tex >= 0)
        map[GB_TEX_EMISSIVE] = tex_map_of(c, mt.emissiveTexture.texCoord,
                                          texture_transform(mt.emissiveTexture.extensions), who,
                                          "emissiveTexture");
    if (g.normal_tex >= 0)
        map[GB_TEX_NORMAL] = tex_map_of(c, mt.normalTexture.texCoord,
                                        texture_transform(mt.normalTexture.extensions), who,
                                        "normalTexture");
    g.normal_scale = float(finite(mt.normalTexture.scale, "normalTexture.scale"));
    g.clearcoat_tex = g.clearcoat_rough_tex = -1;
    if (const tinygltf::Value *e = ext("KHR_materials_clearcoat")) {
        g.clearcoat = clamp01(num(*e, "clearcoatFactor", 0.0, who, c));
        g.clearcoat_roughness = clamp01(num(*e, "clearcoatRoughnessFactor", 0.0, who, c));
        g.clearcoat_tex = ext_texture(c, *e, "clearcoatTexture", 0, who, &map[GB_TEX_CLEARCOAT]);
        g.clearcoat_rough_tex = ext_texture(c, *e, "clearcoatRoughnessTexture", 0, who,
                                            &map[GB_TEX_CLEARCOAT_ROUGH]);
        static const char *const keys[] = {"clearcoatNormalTexture", nullptr};
        warn_ext_texture(c, *e, keys, mi, "KHR_materials_clearcoat");
        // The coat shares the shading normal (common/bsdf.h); the extension leaves it
        // unmapped when it has no normal texture of its own.
        if (g.clearcoat > 0.0f && g.normal_tex >= 0 && !c.warned_coat_normal) {
            c.warned_coat_normal = true;
            gb_warnf("%s: %s: the clearcoat follows normalTexture (KHR_materials_clearcoat leaves it "
                     "unmapped)", n, whob);
        }
    }
    c.mats.push(g);
    for (const gb_tex_map &mp : map)
        c.maps.push(mp);
}

const char *const kSupported[] = {
    "KHR_materials_emissive_strength", "KHR_materials_specular", "KHR_materials_transmission",
    "KHR_materials_ior", "KHR_materials_volume", "KHR_lights_punctual", "KHR_mesh_quantization",
    "KHR_materials_clearcoat", "KHR_texture_transform", nullptr};

bool supported(const std::string &e)
{
    for (int i = 0; kSupported[i]; i++)
        if (e == kSupported[i])
            return true;
    return false;
}

int extras_int(Ctx &c, const tinygltf::Value &ex, const char *key, int si, int lo, int hi)
{
    if (!ex.IsObject() || !ex.Has(key))
        return 0;
    const tinygltf::Value &v = ex.Get(key);
    double d = v.IsNumber() ? v.GetNumberAsDouble() : -1.0;
    if (!v.IsNumber() || !(d >= lo && d <= hi) || d != std::floor(d))
        fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.%s must be an integer in [%d, %d]", c.name,
                       si, key, lo, hi));
    return int(d);
}

// scenes[scene].extras.light_units: "photometric" (the spec's candela and lux) or "radiometric"
// (W/sr and W/m²); absent: photometric.
gb_light_units extras_light_units(Ctx &c, const tinygltf::Value &ex, int si)
{
    if (!ex.IsObject() || !ex.Has("light_units"))
        return GB_LIGHT_UNITS_PHOTOMETRIC;
    const tinygltf::Value &v = ex.Get("light_units");
    if (v.IsString() && v.Get<std::string>() == "photometric")
        return GB_LIGHT_UNITS_PHOTOMETRIC;
    if (v.IsString() && v.Get<std::string>() == "radiometric")
        return GB_LIGHT_UNITS_RADIOMETRIC;
    fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.light_units must be \"photometric\" or "
                   "\"radiometric\"", c.name, si));
}

// A glTF version string (§3.2): two decimal numbers below 10^9 without leading zeros, joined by
// one dot.
bool parse_version(const std::string &v, unsigned long *major, unsigned long *minor)
{
    unsigned long part[2] = {0, 0};
    size_t i = 0;
    for (int k = 0; k < 2; k++) {
        size_t start = i;
        while (i < v.size() && v[i] >= '0' && v[i] <= '9' && i - start < 10)
            part[k] = part[k] * 10 + unsigned(v[i++] - '0');
        size_t len = i - start;
        if (len == 0 || len > 9 || (len > 1 && v[start] == '0'))
            return false;
        if (k == 0 && (i >= v.size() || v[i++] != '.'))
            return false;
    }
    *major = part[0];
    *minor = part[1];
    return i == v.size();
}

// asset.version and asset.minVersion (§3.2). A malformed version is an error: Blender's
// importer refuses every version but "2.0". A later 2.x version loads, with a warning: minor
// versions only add features (§2.2), and minVersion says which ones a reader must have.
void check_asset(Ctx &c, const tinygltf::Model &m)
{
    const char *n = c.name;
    const std::string &v = m.asset.version, &mv = m.asset.minVersion;
    unsigned long major = 0, minor = 0, min_major = 0, min_minor = 0;
    if (!parse_version(v, &major, &minor))
        fail(gb_errorf(GB_GLTF, "%s: asset.version \"%s\" is not a glTF version (<major>.<minor>)",
                       n, v.c_str()));
    if (major != 2)
        fail(gb_errorf(GB_GLTF, "%s: asset.version %s is not supported (gbgi reads glTF 2.x)", n,
                       v.c_str()));
    if (!mv.empty()) {
        if (!parse_version(mv, &min_major, &min_minor))
            fail(gb_errorf(GB_GLTF,
                           "%s: asset.minVersion \"%s\" is not a glTF version (<major>.<minor>)", n,
                           mv.c_str()));
        if (min_major > major || (min_major == major && min_minor > minor))
            fail(gb_errorf(GB_GLTF, "%s: asset.minVersion %s is greater than asset.version %s", n,
                           mv.c_str(), v.c_str()));
        if (min_major != 2 || min_minor != 0)
            fail(gb_errorf(GB_GLTF, "%s: asset.minVersion %s is not supported (gbgi reads glTF 2.0)",
                           n, mv.c_str()));
    }
    if (minor != 0)
        gb_warnf("%s: asset.version %s is read as glTF 2.0 (what later minor versions add is "
                 "ignored)", n, v.c_str());
}

// Node matrices (§3.5.3): matrix excludes translation, rotation and scale (tinygltf drops them:
// raw_json.c warns), and must be a TRS product, so its last row is 0 0 0 1 and its columns are
// orthogonal, none of them zero.
// - a last row other than 0 0 0 1: an error (a projective node transform has no meaning here,
//   and three.js and Blender would each drop that row and render something else);
// - shear (columns not orthogonal): a warning, rendered as written (three.js and Blender
//   decompose the matrix and lose the shear: the images differ, the file still loads);
// - a zero column: a warning (the spec keeps zero scale to `scale`; three.js and Blender read
//   a zero scale, and the instance is skipped as every zero-determinant one is).
void check_node_matrices(Ctx &c, const tinygltf::Model &m)
{
    const char *n = c.name;
    for (size_t i = 0; i < m.nodes.size(); i++) {
        const tinygltf::Node &nd = m.nodes[i];
        if (nd.matrix.size() != 16)
            continue;  // node_local() names the wrong length
        const double *a = nd.matrix.data();
        // Exporters write float32: 0 and 1 are exact there, 1e-6 leaves room for rounding.
        if (!(std::fabs(a[3]) <= 1e-6 && std::fabs(a[7]) <= 1e-6 && std::fabs(a[11]) <= 1e-6 &&
              std::fabs(a[15] - 1.0) <= 1e-6))
            fail(gb_errorf(GB_GLTF, "%s: node %zu: matrix is not affine: its last row is %g %g %g %g, "
                           "glTF requires 0 0 0 1", n, i, a[3], a[7], a[11], a[15]));
        for (int p = 0; p < 3 && !c.warned_shear; p++)
            if (a[4 * p] == 0.0 && a[4 * p + 1] == 0.0 && a[4 * p + 2] == 0.0) {
                c.warned_shear = true;
                gb_warnf("%s: node %zu: matrix column %d is zero (glTF 2.0 gives zero scale with "
                         "scale, not matrix); the node is not rendered", n, i, p);
            }
        for (int p = 0; p < 3 && !c.warned_shear; p++)
            for (int q = p + 1; q < 3; q++) {
                const double *u = a + 4 * p, *w = a + 4 * q;
                double d = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
                double lu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
                double lw = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
                if (std::fabs(d) > 1e-4 * lu * lw && !c.warned_shear) {
                    c.warned_shear = true;
                    gb_warnf("%s: node %zu: matrix has shear (glTF 2.0 requires a translation × "
                             "rotation × scale); rendered as written", n, i);
                }
            }
    }
}

// The node hierarchy must be a set of disjoint strict trees (§3.5.1): no node has two parents,
// no cycles, and a scene lists only root nodes, each once. Errors: Blender's importer asserts on
// a second parent, and three.js silently moves the node to its last parent, so readers disagree
// on what such a file shows. Runs after count_node(), which has bounded shared subtrees
// ("node instances") and found the cycles reachable from the scene.
void check_hierarchy(Ctx &c, const tinygltf::Model &m)
{
    const char *n = c.name;
    const size_t nn = m.nodes.size();
    std::vector<int> parent(nn, -1);
    for (size_t i = 0; i < nn; i++)
        for (int ch : m.nodes[i].children) {
            if (ch < 0 || size_t(ch) >= nn)
                fail(gb_errorf(GB_GLTF, "%s: node %zu: child %d does not exist (%zu nodes)", n, i,
                               ch, nn));
            int p = parent[size_t(ch)];
            if (p == int(i))
                fail(gb_errorf(GB_GLTF, "%s: node %zu lists child %d twice", n, i, ch));
            if (p >= 0)
                fail(gb_errorf(GB_GLTF, "%s: node %d has two parents (nodes %d and %zu): the node "
                               "hierarchy must be a tree", n, ch, p, i));
            parent[size_t(ch)] = int(i);
        }
    // With one parent each, a cycle is a closed walk up the parents: mark each walk's nodes
    // with its start, and stop at a node finished by an earlier walk.
    std::vector<size_t> walk(nn, SIZE_MAX);
    std::vector<char> done(nn, 0);
    for (size_t i = 0; i < nn; i++) {
        size_t k = i;
        while (!done[k] && walk[k] != i) {
            walk[k] = i;
            if (parent[k] < 0)
                break;
            k = size_t(parent[k]);
        }
        if (!done[k] && walk[k] == i && parent[k] >= 0)
            fail(gb_errorf(GB_GLTF, "%s: node %zu: cycle in the node hierarchy", n, k));
        for (k = i; !done[k]; k = size_t(parent[k])) {
            done[k] = 1;
            if (parent[k] < 0)
                break;
        }
    }
    for (size_t si = 0; si < m.scenes.size(); si++) {
        std::vector<char> listed(nn, 0);
        for (int r : m.scenes[si].nodes) {
            if (r < 0 || size_t(r) >= nn)
                fail(gb_errorf(GB_GLTF, "%s: scene %zu: node %d does not exist (%zu nodes)", n, si,
                               r, nn));
            if (parent[size_t(r)] >= 0)
                fail(gb_errorf(GB_GLTF, "%s: scene %zu: node %d is not a root node (it is a child "
                               "of node %d)", n, si, r, parent[size_t(r)]));
            if (listed[size_t(r)])
                fail(gb_errorf(GB_GLTF, "%s: scene %zu lists node %d twice", n, si, r));
            listed[size_t(r)] = 1;
        }
    }
}

double extras_number(Ctx &c, const tinygltf::Value &ex, const char *key, int si, double lo)
{
    const tinygltf::Value &v = ex.Get(key);
    double d = v.IsNumber() ? v.GetNumberAsDouble() : std::nan("");
    if (!std::isfinite(d) || d < lo || d > 1e30)
        fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.%s must be a finite number%s", c.name, si, key,
                       lo > -1e30 ? " >= 0" : ""));
    return d;
}

// The environment keys of scenes[si].extras (scene.h's gb_env_settings): env (a map's path,
// relative to the scene's folder and inside it, as buffer URIs are), env_color ([r, g, b]),
// env_strength, env_rotate (degrees about the up axis).
void read_env_extras(Ctx &c, const tinygltf::Value &ex, int si, gb_scene *s)
{
    gb_env_settings &e = s->env_extras;
    if (!ex.IsObject())
        return;
    if (ex.Has("env")) {
        const tinygltf::Value &v = ex.Get("env");
        std::string rel = v.IsString() ? v.Get<std::string>() : std::string();
        if (!v.IsString() || rel.empty())
            fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.env must be a file name", c.name, si));
        if (escapes(rel))
            fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.env \"%s\" escapes the scene's folder", c.name, si,
                           rel.c_str()));
        if (c.base.empty())
            fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.env \"%s\" needs the scene's folder (a scene in "
                           "memory has none)", c.name, si, rel.c_str()));
        std::string path = c.base + (c.base.back() == '/' ? "" : "/") + rel;
        if (path.size() >= sizeof e.map)
            fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.env: path too long", c.name, si));
        memcpy(e.map, path.c_str(), path.size() + 1);
        e.set |= GB_ENV_SET_MAP;
    }
    if (ex.Has("env_color")) {
        const tinygltf::Value &v = ex.Get("env_color");
        bool ok = v.IsArray() && v.ArrayLen() == 3;
        for (int k = 0; ok && k < 3; k++) {
            double d = v.Get(k).IsNumber() ? v.Get(k).GetNumberAsDouble() : -1.0;
            ok = std::isfinite(d) && d >= 0.0 && d <= 1e30;
            e.color[k] = float(d);
        }
        if (!ok)
            fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.env_color must be 3 finite numbers >= 0", c.name,
                           si));
        e.set |= GB_ENV_SET_COLOR;
    }
    if ((e.set & GB_ENV_SET_MAP) && (e.set & GB_ENV_SET_COLOR))
        fail(gb_errorf(GB_GLTF, "%s: scene %d: extras.env and extras.env_color exclude each other", c.name,
                       si));
    if (ex.Has("env_strength")) {
        e.strength = float(extras_number(c, ex, "env_strength", si, 0.0));
        e.set |= GB_ENV_SET_STRENGTH;
    }
    if (ex.Has("env_rotate")) {
        e.rotate_deg = float(extras_number(c, ex, "env_rotate", si, -1e30));
        e.set |= GB_ENV_SET_ROTATE;
    }
}

// Parses with tinygltf; on failure turns its message into one that names the object.
void parse(Ctx &c, tinygltf::Model &model, const uint8_t *data, size_t size, int is_glb)
{
    tinygltf::TinyGLTF loader;
    tinygltf::FsCallbacks fs = {fs_exists, fs_expand, fs_read, fs_write, &c};
    loader.SetFsCallbacks(fs);
    loader.SetImageLoader(load_image, &c);
    std::string err, warn;
    c.model = &model;
    bool ok = is_glb
                  ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(size), c.base)
                  : loader.LoadASCIIFromString(&model, &err, &warn,
                                               reinterpret_cast<const char *>(data),
                                               unsigned(size), c.base);
    if (ok)
        return;
    const char *n = c.name;
    if (!c.image_err.empty())
        fail(gb_errorf(GB_GLTF, "%s: %s", n, c.image_err.c_str()));
    size_t bi = model.buffers.size();  // tinygltf stops at the first buffer that fails
    size_t p;
    if ((p = err.find("File size mismatch")) != std::string::npos) {
        unsigned long long want = 0, got = 0;
        size_t q = err.find("requestedBytes", p);
        if (q != std::string::npos)
            sscanf(err.c_str() + q, "requestedBytes %llu, but got %llu", &want, &got);
        fail(gb_errorf(GB_GLTF,
                       "%s: buffer %zu (\"%s\"): file has %llu bytes but byteLength is %llu "
                       "(truncated buffer file?)",
                       n, bi, c.last_rel.c_str(), got, want));
    }
    if (err.find("File not found") != std::string::npos ||
        err.find("File read error") != std::string::npos ||
        err.find("File is empty") != std::string::npos) {
        std::string reason = "cannot open";
        for (const FsFailure &f : c.fs_fail)
            if (f.rel == c.last_rel)
                reason = f.reason;
        fail(gb_errorf(GB_GLTF, "%s: buffer %zu (\"%s\"): %s", n, bi, c.last_rel.c_str(),
                       reason.c_str()));
    }
    if (err.find("Failed to decode 'uri'") != std::string::npos &&
        err.find("in Buffer") != std::string::npos)
        fail(gb_errorf(GB_GLTF, "%s: buffer %zu: cannot decode its data URI (or its length is not "
                       "byteLength)", n, bi));
    fail(gb_errorf(GB_GLTF, "%s: invalid glTF: %s", n,
                   err.empty() ? "(no message)" : one_line(err).c_str()));
}

void build(Ctx &c, tinygltf::Model &m, gb_scene *s, const gb_scene_opts *opts)
{
    const char *n = c.name;
    check_asset(c, m);
    for (const std::string &e : m.extensionsRequired)
        if (!supported(e))
            fail(gb_errorf(GB_GLTF, "%s: required extension %s is not supported", n, e.c_str()));
    // §3.12: every extensionsRequired entry must be in extensionsUsed (Blender's importer
    // refuses the file otherwise).
    for (const std::string &e : m.extensionsRequired)
        if (std::find(m.extensionsUsed.begin(), m.extensionsUsed.end(), e) == m.extensionsUsed.end())
            fail(gb_errorf(GB_GLTF, "%s: extension %s is in extensionsRequired but not in "
                           "extensionsUsed", n, e.c_str()));
    for (const std::string &e : m.extensionsUsed) {
        if (e == "KHR_mesh_quantization")
            c.quantization = true;
        else if (!supported(e))
            gb_warnf("%s: extension %s is not supported and is ignored", n, e.c_str());
    }
    for (const std::string &e : m.extensionsRequired)
        if (e == "KHR_mesh_quantization")
            c.quantization = true;
    for (size_t i = 0; i < m.materials.size(); i++)
        convert_material(c, int(i));
    // The scene to show: scene, else 0. A file without scenes is a library of nodes (§3.5.2): it
    // names nothing to render, and readers differ on what to show (three.js shows nothing).
    if (m.scenes.empty())
        fail(gb_errorf(GB_GLTF, "%s: the file has no scenes: nothing to render", n));
    std::vector<int> roots;
    int si = -1;
    {
        si = m.defaultScene >= 0 ? m.defaultScene : 0;
        if (size_t(si) >= m.scenes.size())
            fail(gb_errorf(GB_GLTF, "%s: scene %d does not exist (%zu scenes)", n, si,
                           m.scenes.size()));
        roots = m.scenes[size_t(si)].nodes;
        for (int r : roots)
            if (r < 0 || size_t(r) >= m.nodes.size())
                fail(gb_errorf(GB_GLTF, "%s: scene %d: node %d does not exist (%zu nodes)", n, si,
                               r, m.nodes.size()));
        const tinygltf::Value &ex = m.scenes[size_t(si)].extras;
        s->width = extras_int(c, ex, "width", si, 1, 65536);
        s->height = extras_int(c, ex, "height", si, 1, 65536);
        s->max_depth = extras_int(c, ex, "max_depth", si, 1, 65536);
        c.light_units = extras_light_units(c, ex, si);
        if (opts && opts->light_units != GB_LIGHT_UNITS_FILE)
            c.light_units = gb_light_units(opts->light_units);
        read_env_extras(c, ex, si, s);
    }
    check_node_matrices(c, m);
    // Size the scene before reading any vertex, so that a small file whose node DAG multiplies
    // a mesh fails at once instead of after seconds of flattening.
    {
        std::vector<char> state(m.nodes.size(), 0);
        std::vector<Count> memo(m.nodes.size());
        Count total;
        for (int r : roots) {
            Count k = count_node(c, r, 0, state, memo);
            total.tris += k.tris;
            total.verts += k.verts;
            total.inst += k.inst;
        }
        if (total.inst > double(kMaxInstances))
            fail(gb_errorf(GB_GLTF, "%s: %.0f node instances, more than %zu (shared subtrees "
                           "multiply)", n, total.inst, kMaxInstances));
        if (total.tris > double(GB_SCENE_MAX_TRIANGLES) ||
            total.verts > double(GB_SCENE_MAX_VERTICES))
            fail(gb_errorf(GB_GLTF,
                           "%s: scene too large: %.0f triangles and %.0f vertices after "
                           "instancing (limits %u and %u)",
                           n, total.tris, total.verts, unsigned(GB_SCENE_MAX_TRIANGLES),
                           unsigned(GB_SCENE_MAX_VERTICES)));
    }
    check_hierarchy(c, m);
    c.on_path.assign(m.nodes.size(), 0);
    for (int r : roots)
        visit(c, r, identity(), 0);
    if (c.skipped_prims)
        gb_warnf("%s: skipped %zu point or line primitive%s (only triangles are rendered)", n,
                 c.skipped_prims, c.skipped_prims == 1 ? "" : "s");
    std::stable_sort(c.cams.begin(), c.cams.end(),
                     [](const std::pair<int, gb_camera> &a, const std::pair<int, gb_camera> &b) {
                         return a.first < b.first;
                     });
    // Hand the arrays over to the scene (the last allocation first, so that a failure leaves
    // the scene consistent for gb_scene_free).
    if (!c.cams.empty()) {
        s->cameras = static_cast<gb_camera *>(gb_malloc_array(c.cams.size(), sizeof(gb_camera)));
        if (!s->cameras)
            throw std::bad_alloc();
        for (size_t i = 0; i < c.cams.size(); i++)
            s->cameras[i] = c.cams[i].second;
        s->num_cameras = uint32_t(c.cams.size());
    }
    s->num_vertices = uint32_t(c.pos.n / 3);
    s->num_triangles = uint32_t(c.idx.n / 3);
    s->num_materials = uint32_t(c.mats.n);
    s->num_textures = uint32_t(c.texs.n);
    s->num_lights = uint32_t(c.lights.n);
    s->positions = c.pos.release();
    s->normals = c.nrm.release();
    s->uvs = c.uv.release();
    s->uvs1 = c.has_uv1 ? c.uv1.release() : nullptr;
    s->colors = c.has_col ? c.col.release() : nullptr;
    // A scene whose every texture is read through TEXCOORD_0 untransformed has no mappings:
    // its lookups take the path they took before mappings existed.
    bool mapped = false;
    for (size_t i = 0; i < c.maps.n; i++)
        mapped |= c.maps.p[i].texcoord != 0 || c.maps.p[i].transformed != 0;
    s->tex_maps = mapped ? c.maps.release() : nullptr;
    s->indices = c.idx.release();
    s->tri_material = c.tri_mat.release();
    s->materials = c.mats.release();
    s->textures = c.texs.release();
    s->lights = c.lights.release();
}

std::string dir_of(const char *path)
{
    std::string p(path);
    size_t k = p.find_last_of('/');
    if (k == std::string::npos)
        return ".";
    if (k == 0)
        return "/";
    return p.substr(0, k);
}

}  // namespace

// gb_scene_load_memory() after the raw checks: tinygltf, then the flattening.
static gb_status gb_scene_load_checked(const char *name, const void *data, size_t size, int is_glb,
                                       const char *base_dir, const gb_scene_opts *opts,
                                       gb_scene **out)
{
    gb_status st = GB_OK;
    if (size > 0xFFFFFFF0u)
        return gb_errorf(GB_GLTF, "%s: file larger than 4 GiB", name);
    gb_scene *s = gb_scene_alloc(name);
    if (!s)
        return gb_errorf(GB_NOMEM, "%s: out of memory", name);
    try {
        Ctx c;
        c.name = name;
        c.base = base_dir ? base_dir : "";
        tinygltf::Model model;
        parse(c, model, static_cast<const uint8_t *>(data), size, is_glb);
        build(c, model, s, opts);
    } catch (const LoadError &e) {
        st = e.st;
    } catch (const std::bad_alloc &) {
        st = gb_errorf(GB_NOMEM, "%s: out of memory", name);
    } catch (const std::exception &e) {
        st = gb_errorf(GB_GLTF, "%s: invalid glTF: %s", name, e.what());
    } catch (...) {
        st = gb_errorf(GB_GLTF, "%s: invalid glTF", name);
    }
    if (!st)
        st = gb_scene_finish(s, name);
    if (st) {
        gb_scene_free(s);
        return st;
    }
    *out = s;
    return GB_OK;
}

extern "C" gb_status gb_scene_load_memory(const char *name, const void *data, size_t size,
                                          const char *base_dir, const gb_scene_opts *opts,
                                          gb_scene **out)
{
    *out = nullptr;
    if (opts && opts->light_units > GB_LIGHT_UNITS_RADIOMETRIC)
        return gb_errorf(GB_USAGE, "%s: light_units %u is not a gb_light_units value", name,
                         unsigned(opts->light_units));
    int is_glb = 0;
    const uint8_t *json = nullptr;
    size_t json_len = 0;
    gb_status st = gb_scene_precheck(name, static_cast<const uint8_t *>(data), size, &is_glb,
                                     &json, &json_len);
    if (st)
        return st;
    // Integers tinygltf would misread are checked on the raw JSON; those written as 1.0 or 1e2
    // come back rewritten, and a GLB is then rebuilt around the new JSON chunk.
    char *fixed = nullptr;
    size_t fixed_len = 0;
    if ((st = gb_scene_check_raw_json(name, json, json_len, &fixed, &fixed_len)))
        return st;
    uint8_t *rebuilt = nullptr;
    if (fixed && !is_glb) {
        data = fixed;
        size = fixed_len;
    } else if (fixed) {
        const uint8_t *in = static_cast<const uint8_t *>(data);
        size_t pad = (4 - fixed_len % 4) % 4, rest = size - (20 + json_len);
        size_t total = 20 + fixed_len + pad + rest;
        if (total > 0xFFFFFFF0u || !(rebuilt = static_cast<uint8_t *>(gb_malloc(total)))) {
            gb_free(fixed);
            return total > 0xFFFFFFF0u ? gb_errorf(GB_GLTF, "%s: file larger than 4 GiB", name)
                                       : gb_errorf(GB_NOMEM, "%s: out of memory", name);
        }
        const uint32_t head[5] = {0x46546C67u, 2u, uint32_t(total), uint32_t(fixed_len + pad),
                                  0x4E4F534Au};
        for (int k = 0; k < 5; k++)
            for (int b = 0; b < 4; b++)
                rebuilt[4 * k + b] = uint8_t(head[k] >> (8 * b));
        memcpy(rebuilt + 20, fixed, fixed_len);
        memset(rebuilt + 20 + fixed_len, ' ', pad);
        memcpy(rebuilt + 20 + fixed_len + pad, in + 20 + json_len, rest);
        gb_free(fixed);
        fixed = nullptr;
        data = rebuilt;
        size = total;
    }
    st = gb_scene_load_checked(name, data, size, is_glb, base_dir, opts, out);
    gb_free(fixed);
    gb_free(rebuilt);
    return st;
}

extern "C" gb_status gb_scene_load(const char *path, const gb_scene_opts *opts, gb_scene **out)
{
    *out = nullptr;
    char *data = nullptr;
    size_t size = 0;
    struct stat sb;
    if (stat(path, &sb) == 0 && !S_ISREG(sb.st_mode))
        return gb_errorf(GB_IO, "%s: cannot open: not a regular file", path);
    gb_status st = gb_file_read_all(path, &data, &size);
    if (st)
        return st;
    std::string base;
    try {
        base = dir_of(path);
    } catch (...) {
        gb_free(data);
        return gb_errorf(GB_NOMEM, "%s: out of memory", path);
    }
    st = gb_scene_load_memory(path, data, size, base.c_str(), opts, out);
    gb_free(data);
    return st;
}
