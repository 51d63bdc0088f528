/* SPDX-License-Identifier: MIT */
#include "trace/shade.h"

#include <math.h>
#include <stddef.h>

/* Out of line: the rare paths of the hot functions below (normal maps, emissive textures,
 * clearcoats, vertex colours), which inlined made every hit pay for their registers
 * (callgrind: gb_surface_from_hit 2.0M instructions dearer, 11%, on a scene with none). */
#if defined(__GNUC__)
#define GB_COLD __attribute__((noinline, cold))
#else
#define GB_COLD
#endif

static int wrap_coord(int i, int n, uint32_t mode)
{
    if (mode == GB_WRAP_CLAMP)
        return i < 0 ? 0 : (i >= n ? n - 1 : i);
    if (mode == GB_WRAP_MIRROR) {
        int period = 2 * n;
        int m = i % period;
        if (m < 0)
            m += period;
        return m < n ? m : period - 1 - m;
    }
    int m = i % n;
    return m < 0 ? m + n : m;
}

void gb_texture_sample(const gb_texture *t, float u, float v, float *out)
{
    if (!t || t->width <= 0 || t->height <= 0 || !t->rgba || !isfinite(u) || !isfinite(v)) {
        out[0] = out[1] = out[2] = out[3] = 1.0f;
        return;
    }
    /* Keep coordinates in a range where float → int cannot overflow; repeat is periodic. */
    u = fmodf(u, 4096.0f);
    v = fmodf(v, 4096.0f);
    float x = u * (float)t->width - 0.5f, y = v * (float)t->height - 0.5f;
    if (t->nearest) {
        int ix = wrap_coord((int)floorf(x + 0.5f), t->width, t->wrap_s);
        int iy = wrap_coord((int)floorf(y + 0.5f), t->height, t->wrap_t);
        const float *p = &t->rgba[4 * ((size_t)iy * t->width + ix)];
        for (int k = 0; k < 4; k++)
            out[k] = p[k];
        return;
    }
    float fx = floorf(x), fy = floorf(y);
    float ax = x - fx, ay = y - fy;
    int x0 = wrap_coord((int)fx, t->width, t->wrap_s), x1 = wrap_coord((int)fx + 1, t->width, t->wrap_s);
    int y0 = wrap_coord((int)fy, t->height, t->wrap_t), y1 = wrap_coord((int)fy + 1, t->height, t->wrap_t);
    const float *p00 = &t->rgba[4 * ((size_t)y0 * t->width + x0)];
    const float *p10 = &t->rgba[4 * ((size_t)y0 * t->width + x1)];
    const float *p01 = &t->rgba[4 * ((size_t)y1 * t->width + x0)];
    const float *p11 = &t->rgba[4 * ((size_t)y1 * t->width + x1)];
    for (int k = 0; k < 4; k++)
        out[k] = (p00[k] * (1.0f - ax) + p10[k] * ax) * (1.0f - ay) + (p01[k] * (1.0f - ax) + p11[k] * ax) * ay;
}

static const gb_texture *tex_of(const gb_scene *s, int i)
{
    return (i >= 0 && (uint32_t)i < s->num_textures) ? &s->textures[i] : 0;
}

/* The coordinates in the texture of slot `slot` of material mat at a point whose TEXCOORD_0 and
 * TEXCOORD_1 are uv[0..1] and uv[2..3] (DESIGN §2: UV set and KHR_texture_transform per
 * reference). Without a mapping (tex_maps NULL, TEXCOORD_0 untransformed) uv[0..1] exactly. */
static void map_uv(const gb_scene *sc, uint32_t mat, int slot, const float *uv, float *u, float *v)
{
    *u = uv[0];
    *v = uv[1];
    if (!sc->tex_maps)
        return;
    const gb_tex_map *mp = &sc->tex_maps[(size_t)mat * GB_TEX_SLOTS + (size_t)slot];
    if (mp->texcoord == 1u) {
        *u = uv[2];
        *v = uv[3];
    }
    if (mp->transformed) {
        float x = *u, y = *v;
        *u = mp->m[0] * x + mp->m[1] * y + mp->m[2];
        *v = mp->m[3] * x + mp->m[4] * y + mp->m[5];
    }
}

/* gb_material_texture() of a texture already looked up (not NULL). */
static void sample_mapped(const gb_scene *sc, uint32_t mat, int slot, const gb_texture *t, const float *uv, float *out)
{
    float u, v;
    map_uv(sc, mat, slot, uv, &u, &v);
    gb_texture_sample(t, u, v, out);
}

void gb_material_texture(const gb_scene *sc, uint32_t mat, int slot, int tex, const float *uv, float *out)
{
    sample_mapped(sc, mat, slot, tex_of(sc, tex), uv, out);
}

/* TEXCOORD_0 and TEXCOORD_1 of vertex i in uv[0..3] (TEXCOORD_1 is 0 when the scene has none). */
static void vertex_uvs(const gb_scene *sc, uint32_t i, float *uv)
{
    uv[0] = sc->uvs[2 * (size_t)i];
    uv[1] = sc->uvs[2 * (size_t)i + 1];
    uv[2] = sc->uvs1 ? sc->uvs1[2 * (size_t)i] : 0.0f;
    uv[3] = sc->uvs1 ? sc->uvs1[2 * (size_t)i + 1] : 0.0f;
}

/* Both UV sets interpolated at barycentrics (b0, b1, b2) of the triangle with vertices ix. */
static inline void hit_uvs(const gb_scene *sc, const uint32_t *ix, float b0, float b1, float b2, float *uv)
{
    const float *t = sc->uvs, *t1 = sc->uvs1;
    uv[0] = b0 * t[2 * ix[0]] + b1 * t[2 * ix[1]] + b2 * t[2 * ix[2]];
    uv[1] = b0 * t[2 * ix[0] + 1] + b1 * t[2 * ix[1] + 1] + b2 * t[2 * ix[2] + 1];
    uv[2] = t1 ? b0 * t1[2 * ix[0]] + b1 * t1[2 * ix[1]] + b2 * t1[2 * ix[2]] : 0.0f;
    uv[3] = t1 ? b0 * t1[2 * ix[0] + 1] + b1 * t1[2 * ix[1] + 1] + b2 * t1[2 * ix[2] + 1] : 0.0f;
}

/* COLOR_0 (linear RGBA) interpolated at (b0, b1, b2), or opaque white without vertex colours. */
static void hit_color(const gb_scene *sc, const uint32_t *ix, float b0, float b1, float b2, float *rgba)
{
    for (int k = 0; k < 4; k++)
        rgba[k] = sc->colors ? b0 * sc->colors[4 * (size_t)ix[0] + k] + b1 * sc->colors[4 * (size_t)ix[1] + k] +
                                   b2 * sc->colors[4 * (size_t)ix[2] + k]
                             : 1.0f;
}

/* The clearcoat factor and perceptual roughness of material mat at uv (textures multiplied in). */
static void coat_at(const gb_scene *sc, uint32_t mat, const float *uv, float *factor, float *rough)
{
    const gb_material *m = &sc->materials[mat];
    float tx[4];
    *factor = m->clearcoat;
    *rough = m->clearcoat_roughness;
    if (tex_of(sc, m->clearcoat_tex)) {
        gb_material_texture(sc, mat, GB_TEX_CLEARCOAT, m->clearcoat_tex, uv, tx);
        *factor *= tx[0];
    }
    if (tex_of(sc, m->clearcoat_rough_tex)) {
        gb_material_texture(sc, mat, GB_TEX_CLEARCOAT_ROUGH, m->clearcoat_rough_tex, uv, tx);
        *rough *= tx[1];
    }
}

float gb_surface_coverage(const gb_scene *sc, uint32_t tri, float b1, float b2)
{
    uint32_t mat = sc->tri_material[tri];
    const gb_material *m = &sc->materials[mat];
    if (m->alpha_mode == GB_ALPHA_OPAQUE)
        return 1.0f;
    const uint32_t *ix = &sc->indices[3 * (size_t)tri];
    float b0 = 1.0f - b1 - b2, a = m->base_alpha;
    if (tex_of(sc, m->base_color_tex)) {
        float uv[4], tx[4];
        hit_uvs(sc, ix, b0, b1, b2, uv);
        gb_material_texture(sc, mat, GB_TEX_BASE_COLOR, m->base_color_tex, uv, tx);
        a *= tx[3];
    }
    if (sc->colors) {
        float c[4];
        hit_color(sc, ix, b0, b1, b2, c);
        a *= c[3];
    }
    if (m->alpha_mode == GB_ALPHA_MASK)
        return a >= m->alpha_cutoff ? 1.0f : 0.0f;
    return a > 0.0f ? (a < 1.0f ? a : 1.0f) : 0.0f;
}

/* The normal of normal texture nt (material mat, reference GB_TEX_NORMAL) at the point of
 * triangle ix whose UV sets are uv, around the interpolated normal ns, or ns where the texture
 * gives no usable normal (ng: the geometric normal). The tangent comes from the parameterisation of the
 * normal texture's own coordinates (its UV set, transformed), as glTF-Sample-Viewer does
 * without TANGENT: T follows increasing u, B = N × T. */
GB_COLD static gb_vec3 normal_mapped(const gb_scene *sc, uint32_t mat, const gb_texture *nt, const uint32_t *ix,
                                     const float *uv, gb_vec3 ns, gb_vec3 ng)
{
    const gb_material *m = &sc->materials[mat];
    gb_vec3 p0 = gb_vec3_load(sc->positions, ix[0]);
    gb_vec3 p1 = gb_vec3_load(sc->positions, ix[1]);
    gb_vec3 p2 = gb_vec3_load(sc->positions, ix[2]);
    float w0[4], w1[4], w2[4], u0, v0, u1, v1, u2, v2;
    vertex_uvs(sc, ix[0], w0);
    vertex_uvs(sc, ix[1], w1);
    vertex_uvs(sc, ix[2], w2);
    map_uv(sc, mat, GB_TEX_NORMAL, w0, &u0, &v0);
    map_uv(sc, mat, GB_TEX_NORMAL, w1, &u1, &v1);
    map_uv(sc, mat, GB_TEX_NORMAL, w2, &u2, &v2);
    float du1 = u1 - u0, dv1 = v1 - v0, du2 = u2 - u0, dv2 = v2 - v0;
    float det = du1 * dv2 - du2 * dv1;
    if (!(fabsf(det) > 1e-20f))
        return ns;
    gb_vec3 e1 = gb_vec3_sub(p1, p0), e2 = gb_vec3_sub(p2, p0);
    gb_vec3 t = gb_vec3_scale(gb_vec3_sub(gb_vec3_scale(e1, dv2), gb_vec3_scale(e2, dv1)), 1.0f / det);
    t = gb_vec3_normalize(gb_vec3_madd(t, ns, -gb_vec3_dot(ns, t)));
    if (!(gb_vec3_dot(t, t) > 0.5f))
        return ns;
    gb_vec3 b = gb_vec3_cross(ns, t);
    float tx[4];
    sample_mapped(sc, mat, GB_TEX_NORMAL, nt, uv, tx);
    float x = (2.0f * tx[0] - 1.0f) * m->normal_scale, y = (2.0f * tx[1] - 1.0f) * m->normal_scale;
    float z = 2.0f * tx[2] - 1.0f;
    gb_vec3 nm =
        gb_vec3_normalize(gb_vec3_add(gb_vec3_add(gb_vec3_scale(t, x), gb_vec3_scale(b, y)), gb_vec3_scale(ns, z)));
    return gb_vec3_is_finite(nm) && gb_vec3_dot(nm, ng) > 1e-3f ? nm : ns;
}

/* base × COLOR_0 at the point (b0, b1, b2) of triangle ix. */
GB_COLD static gb_vec3 tinted(const gb_scene *sc, const uint32_t *ix, float b0, float b1, float b2, gb_vec3 base)
{
    float c[4];
    hit_color(sc, ix, b0, b1, b2, c);
    return gb_vec3_mul(base, gb_v3(c[0], c[1], c[2]));
}

/* Adds the clearcoat of s's material at uv to s->bsdf. */
GB_COLD static void coat_surface(const gb_scene *sc, gb_surface *s, const float *uv)
{
    float cc, ccr;
    coat_at(sc, s->material, uv, &cc, &ccr);
    gb_bsdf_add_coat(&s->bsdf, cc, ccr);
}

void gb_surface_from_hit(const gb_tracer *tr, const gb_ray_hit *h, gb_surface *s)
{
    const gb_scene *sc = tr->scene;
    const uint32_t *ix = &sc->indices[3 * h->tri];
    float b1 = h->b1, b2 = h->b2, b0 = 1.0f - b1 - b2;
    gb_vec3 p0 = gb_vec3_load(sc->positions, ix[0]);
    gb_vec3 p1 = gb_vec3_load(sc->positions, ix[1]);
    gb_vec3 p2 = gb_vec3_load(sc->positions, ix[2]);
    /* Interpolating the triangle is more precise than org + t·dir far from the origin. */
    s->p = gb_vec3_add(gb_vec3_add(gb_vec3_scale(p0, b0), gb_vec3_scale(p1, b1)), gb_vec3_scale(p2, b2));
    s->ng = gb_vec3_load(tr->tri_ng, h->tri);
    s->tri = h->tri;
    s->material = sc->tri_material[h->tri];
    const gb_material *m = &sc->materials[s->material];

    gb_vec3 n0 = gb_vec3_load(sc->normals, ix[0]);
    gb_vec3 n1 = gb_vec3_load(sc->normals, ix[1]);
    gb_vec3 n2 = gb_vec3_load(sc->normals, ix[2]);
    gb_vec3 ns = gb_vec3_add(gb_vec3_add(gb_vec3_scale(n0, b0), gb_vec3_scale(n1, b1)), gb_vec3_scale(n2, b2));
    float uv[4];
    hit_uvs(sc, ix, b0, b1, b2, uv);
    s->u = uv[0];
    s->v = uv[1];
    ns = gb_vec3_normalize(ns);
    if (!(gb_vec3_dot(ns, ns) > 0.5f) || !gb_vec3_is_finite(ns))
        ns = s->ng;
    /* The shading normal lives on the geometric front side so that "outside" means the same
     * for both (DESIGN §2: the front face of a volume is outside). */
    if (gb_vec3_dot(ns, s->ng) < 0.0f)
        ns = gb_vec3_neg(ns);
    s->n_smooth = ns;

    const gb_texture *nt = tex_of(sc, m->normal_tex);
    if (nt)
        ns = normal_mapped(sc, s->material, nt, ix, uv, ns, s->ng);
    s->ns = ns;
    s->frame = gb_frame_from_normal(ns);

    gb_vec3 base = gb_v3(m->base_color[0], m->base_color[1], m->base_color[2]);
    float metallic = m->metallic, rough = m->roughness;
    const gb_texture *bt = tex_of(sc, m->base_color_tex);
    if (bt) {
        float tx[4];
        sample_mapped(sc, s->material, GB_TEX_BASE_COLOR, bt, uv, tx);
        base = gb_vec3_mul(base, gb_v3(tx[0], tx[1], tx[2]));
    }
    if (sc->colors)
        base = tinted(sc, ix, b0, b1, b2, base);
    const gb_texture *mt = tex_of(sc, m->metal_rough_tex);
    if (mt) {
        float tx[4];
        sample_mapped(sc, s->material, GB_TEX_METAL_ROUGH, mt, uv, tx);
        rough *= tx[1];
        metallic *= tx[2];
    }
    s->Le = gb_v3(m->emissive[0], m->emissive[1], m->emissive[2]);
    const gb_texture *et = tex_of(sc, m->emissive_tex);
    if (et && gb_vec3_max_comp(s->Le) > 0.0f) {
        float tx[4];
        sample_mapped(sc, s->material, GB_TEX_EMISSIVE, et, uv, tx);
        s->Le = gb_vec3_mul(s->Le, gb_v3(tx[0], tx[1], tx[2]));
    }
    s->double_sided = (m->flags & GB_MAT_DOUBLE_SIDED) != 0;
    s->bsdf = gb_bsdf_make(base, metallic, rough,
                           gb_v3(m->specular_color[0], m->specular_color[1], m->specular_color[2]), m->specular,
                           m->transmission, m->ior, m->flags);
    if (m->clearcoat > 0.0f)
        coat_surface(sc, s, uv);
}

gb_vec3 gb_surface_emission(const gb_surface *s, gb_vec3 w)
{
    float c = gb_vec3_dot(w, s->ng);
    if (c > 0.0f || (s->double_sided && c < 0.0f)) {
        /* KHR_materials_clearcoat: the coat lies over the emission too. */
        if (gb_bsdf_has_coat(&s->bsdf))
            return gb_vec3_scale(s->Le, 1.0f - gb_bsdf_coat_weight(&s->bsdf, gb_vec3_dot(w, s->n_smooth)));
        return s->Le;
    }
    return gb_v3s(0.0f);
}

/* gb_emission_at() where the emission has a texture or lies under a clearcoat. */
GB_COLD static gb_vec3 emission_mapped(const gb_scene *sc, uint32_t tri, float b1, float b2, gb_vec3 ng, gb_vec3 w,
                                       gb_vec3 Le)
{
    uint32_t mat = sc->tri_material[tri];
    const gb_material *m = &sc->materials[mat];
    const gb_texture *et = tex_of(sc, m->emissive_tex);
    const uint32_t *ix = &sc->indices[3 * tri];
    float b0 = 1.0f - b1 - b2, uv[4];
    hit_uvs(sc, ix, b0, b1, b2, uv);
    if (et) {
        float tx[4];
        sample_mapped(sc, mat, GB_TEX_EMISSIVE, et, uv, tx);
        Le = gb_vec3_mul(Le, gb_v3(tx[0], tx[1], tx[2]));
    }
    if (m->clearcoat > 0.0f) {
        /* The coat's Fresnel at the interpolated normal (the coat is not normal-mapped when
         * the extension gives it no normal texture), as gb_surface_emission() does. */
        float cc, ccr;
        coat_at(sc, mat, uv, &cc, &ccr);
        gb_vec3 ns = gb_vec3_add(gb_vec3_add(gb_vec3_scale(gb_vec3_load(sc->normals, ix[0]), b0),
                                             gb_vec3_scale(gb_vec3_load(sc->normals, ix[1]), b1)),
                                 gb_vec3_scale(gb_vec3_load(sc->normals, ix[2]), b2));
        ns = gb_vec3_normalize(ns);
        if (!(gb_vec3_dot(ns, ns) > 0.5f) || !gb_vec3_is_finite(ns))
            ns = ng;
        gb_bsdf coat = gb_bsdf_make(gb_v3s(0.0f), 0.0f, 1.0f, gb_v3s(1.0f), 0.0f, 0.0f, 1.5f, 0u);
        gb_bsdf_add_coat(&coat, cc, ccr);
        if (gb_bsdf_has_coat(&coat))
            Le = gb_vec3_scale(Le, 1.0f - gb_bsdf_coat_weight(&coat, gb_vec3_dot(w, ns)));
    }
    return Le;
}

gb_vec3 gb_emission_at(const gb_tracer *tr, uint32_t tri, float b1, float b2, gb_vec3 ng, gb_vec3 w)
{
    const gb_scene *sc = tr->scene;
    const gb_material *m = &sc->materials[sc->tri_material[tri]];
    float c = gb_vec3_dot(w, ng);
    if (!(c > 0.0f || ((m->flags & GB_MAT_DOUBLE_SIDED) && c < 0.0f)))
        return gb_v3s(0.0f);
    gb_vec3 Le = gb_v3(m->emissive[0], m->emissive[1], m->emissive[2]);
    if (tex_of(sc, m->emissive_tex) || m->clearcoat > 0.0f)
        return emission_mapped(sc, tri, b1, b2, ng, w, Le);
    return Le;
}
