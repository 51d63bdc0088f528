/* SPDX-License-Identifier: MIT */
#include "trace/tracer.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <string.h>

#include "common/rng.h"
#include "core/alloc.h"
#include "core/log.h"
#include "scene/environment.h"
#include "trace/shade.h"

static void embree_error(void *user, enum RTCError code, const char *str)
{
    (void)user;
    gb_logf(GB_LOG_ERROR, "embree: error %d: %s", (int)code, str ? str : "");
}

static float luminance3(const float *c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }

/* Mean of a texture's RGB luminance, used only to weight the light-selection distribution. */
static float texture_mean_luminance(const gb_scene *s, int tex)
{
    if (tex < 0 || (uint32_t)tex >= s->num_textures)
        return 1.0f;
    const gb_texture *t = &s->textures[tex];
    double sum = 0.0;
    size_t n = (size_t)t->width * (size_t)t->height;
    for (size_t i = 0; i < n; i++)
        sum += luminance3(&t->rgba[4 * i]);
    return n ? (float)(sum / (double)n) : 0.0f;
}

static gb_status build_emitters(gb_tracer *tr)
{
    const gb_scene *s = tr->scene;
    gb_status st = GB_OK;
    float *mat_lum = gb_malloc_array(s->num_materials ? s->num_materials : 1, sizeof(float));
    double *power = NULL;
    if (!mat_lum)
        return gb_errorf(GB_NOMEM, "tracer: out of memory for the emitter table");
    uint32_t count = s->num_lights;
    for (uint32_t m = 0; m < s->num_materials; m++) {
        const gb_material *mat = &s->materials[m];
        float l = luminance3(mat->emissive);
        if (l > 0.0f && mat->emissive_tex >= 0)
            l *= texture_mean_luminance(s, mat->emissive_tex);
        mat_lum[m] = l;
    }
    for (uint32_t t = 0; t < s->num_triangles; t++)
        if (mat_lum[s->tri_material[t]] > 0.0f && tr->tri_area[t] > 0.0f)
            count++;
    tr->env = s->env;
    if (s->env && s->env->flux > 0.0)
        count++;
    tr->emitters = gb_malloc_array(count ? count : 1, sizeof(gb_emitter));
    tr->emitter_cdf = gb_malloc_array((size_t)count + 1, sizeof(float));
    tr->tri_pick_pdf = gb_calloc(s->num_triangles ? s->num_triangles : 1, sizeof(float));
    power = gb_malloc_array(count ? count : 1, sizeof(double));
    if (!tr->emitters || !tr->emitter_cdf || !tr->tri_pick_pdf || !power) {
        st = gb_errorf(GB_NOMEM, "tracer: out of memory for %u emitters", count);
        goto done;
    }
    uint32_t k = 0;
    for (uint32_t t = 0; t < s->num_triangles; t++) {
        const gb_material *mat = &s->materials[s->tri_material[t]];
        float l = mat_lum[s->tri_material[t]];
        if (!(l > 0.0f && tr->tri_area[t] > 0.0f))
            continue;
        tr->emitters[k].kind = GB_EMITTER_TRIANGLE;
        tr->emitters[k].index = t;
        power[k] = (double)l * tr->tri_area[t] * GB_PI * ((mat->flags & GB_MAT_DOUBLE_SIDED) ? 2.0 : 1.0);
        k++;
    }
    for (uint32_t i = 0; i < s->num_lights; i++) {
        const gb_light *L = &s->lights[i];
        double p = luminance3(L->intensity);
        if (L->type == GB_LIGHT_DIRECTIONAL)
            p *= GB_PI * (double)tr->scene_radius * tr->scene_radius;
        else
            p *= 4.0 * GB_PI;
        tr->emitters[k].kind = GB_EMITTER_PUNCTUAL;
        tr->emitters[k].index = i;
        power[k] = p > 0.0 ? p : 0.0;
        k++;
    }
    if (s->env && s->env->flux > 0.0) {
        tr->emitters[k].kind = GB_EMITTER_ENVIRONMENT;
        tr->emitters[k].index = 0;
        power[k] = s->env->flux; /* any positive weight: its share is fixed below */
        k++;
    }
    double total = 0.0;
    for (uint32_t i = 0; i < count; i++)
        total += power[i];
    if (s->env && s->env->flux > 0.0 && count > 1 && total > power[count - 1]) {
        /* The environment takes half of the NEE samples when other lights exist (gb_tracer_create). */
        double others = total - power[count - 1];
        power[count - 1] = others;
        total = 2.0 * others;
    }
    tr->num_emitters = total > 0.0 ? count : 0;
    tr->emitter_cdf[0] = 0.0f;
    double acc = 0.0;
    for (uint32_t i = 0; i < tr->num_emitters; i++) {
        acc += power[i];
        tr->emitter_cdf[i + 1] = (float)(acc / total);
        if (tr->emitters[i].kind == GB_EMITTER_TRIANGLE)
            tr->tri_pick_pdf[tr->emitters[i].index] = (float)(power[i] / total);
        else if (tr->emitters[i].kind == GB_EMITTER_ENVIRONMENT)
            tr->env_pick = (float)(power[i] / total);
    }
    if (tr->num_emitters)
        tr->emitter_cdf[tr->num_emitters] = 1.0f;
done:
    gb_free(power);
    gb_free(mat_lum);
    return st;
}

/* The fields of Embree's ray and hit packets of runtime size N (rtcore_ray.h's RTCRayN_* and
 * RTCHitN_* accessors, which only C++ gets): structures of arrays of N floats or ints each. */
enum { RAYN_ORG_X = 0, RAYN_DIR_X = 4 };
enum { HITN_U = 3, HITN_V = 4, HITN_PRIM_ID = 5 };

/* The BLEND decision: a uniform number in [0, 1) from the ray's origin and direction bits and
 * the triangle, so that it is a pure function of the query (Embree may offer one triangle more
 * than once: spatial splits put it in several leaves) and the same whatever thread traces it
 * (DESIGN §2, random numbers). */
static float blend_u01(const float *rayn, unsigned n, unsigned i, uint32_t tri)
{
    uint64_t h = gb_mix64(0x8f1bbcdcca62c1d6ull ^ tri);
    for (int k = 0; k < 3; k++) {
        uint32_t o, d;
        memcpy(&o, &rayn[(RAYN_ORG_X + k) * n + i], 4);
        memcpy(&d, &rayn[(RAYN_DIR_X + k) * n + i], 4);
        h = gb_mix64(h ^ (((uint64_t)o << 32) | d));
    }
    return (float)(h >> 40) * (1.0f / 16777216.0f);
}

/* Intersection and occlusion filter of geometry 1 (non-opaque triangles): a candidate hit is
 * rejected where the surface's coverage says the ray goes through (MASK: a hole; BLEND: with
 * probability 1 − alpha). */
static void alpha_filter(const struct RTCFilterFunctionNArguments *args)
{
    const gb_tracer *tr = args->geometryUserPtr;
    const float *rayn = (const float *)args->ray, *hitn = (const float *)args->hit;
    const unsigned *hitu = (const unsigned *)args->hit;
    unsigned n = args->N;
    for (unsigned i = 0; i < n; i++) {
        if (args->valid[i] != -1)
            continue;
        uint32_t tri = tr->geom_tri[1][hitu[HITN_PRIM_ID * n + i]];
        float cov = gb_surface_coverage(tr->scene, tri, hitn[HITN_U * n + i], hitn[HITN_V * n + i]);
        if (cov >= 1.0f)
            continue;
        if (!(cov > 0.0f) || blend_u01(rayn, n, i, tri) >= cov)
            args->valid[i] = 0;
    }
}

/* Adds the triangles list[0..n) of the scene (all of them when list is NULL) to rs as geometry
 * id, with the alpha filter when filter is set. */
static gb_status attach_triangles(gb_tracer *tr, RTCDevice dev, RTCScene rs, unsigned id, const uint32_t *list,
                                  uint32_t n, int filter)
{
    const gb_scene *scene = tr->scene;
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                        scene->num_vertices);
    unsigned *ib = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n);
    if (!vb || !ib) {
        rtcReleaseGeometry(geom);
        return gb_errorf(GB_EMBREE, "embree: cannot allocate geometry buffers for %u triangles", n);
    }
    memcpy(vb, scene->positions, (size_t)scene->num_vertices * 3 * sizeof(float));
    if (!list)
        memcpy(ib, scene->indices, (size_t)n * 3 * sizeof(unsigned));
    else
        for (uint32_t t = 0; t < n; t++)
            memcpy(&ib[3 * (size_t)t], &scene->indices[3 * (size_t)list[t]], 3 * sizeof(unsigned));
    if (filter) {
        rtcSetGeometryUserData(geom, tr);
        rtcSetGeometryIntersectFilterFunction(geom, alpha_filter);
        rtcSetGeometryOccludedFilterFunction(geom, alpha_filter);
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(rs, geom, id);
    rtcReleaseGeometry(geom);
    return GB_OK;
}

gb_status gb_tracer_create(const gb_scene *scene, gb_tracer **out)
{
    gb_status st = GB_OK;
    *out = NULL;
    gb_tracer *tr = gb_calloc(1, sizeof *tr);
    if (!tr)
        return gb_errorf(GB_NOMEM, "tracer: out of memory");
    tr->scene = scene;
    uint32_t nt = scene->num_triangles;
    tr->tri_ng = gb_malloc_array((size_t)(nt ? nt : 1) * 3, sizeof(float));
    tr->tri_area = gb_malloc_array(nt ? nt : 1, sizeof(float));
    if (!tr->tri_ng || !tr->tri_area) {
        st = gb_errorf(GB_NOMEM, "tracer: out of memory for %u triangles", nt);
        goto fail;
    }
    for (uint32_t t = 0; t < nt; t++) {
        const uint32_t *ix = &scene->indices[3 * t];
        gb_vec3 p0 = gb_vec3_load(scene->positions, ix[0]);
        gb_vec3 p1 = gb_vec3_load(scene->positions, ix[1]);
        gb_vec3 p2 = gb_vec3_load(scene->positions, ix[2]);
        gb_vec3 c = gb_vec3_cross(gb_vec3_sub(p1, p0), gb_vec3_sub(p2, p0));
        float len = gb_vec3_length(c);
        tr->tri_area[t] = 0.5f * len;
        gb_vec3_store(tr->tri_ng, t, len > 0.0f ? gb_vec3_scale(c, 1.0f / len) : gb_v3(0.0f, 0.0f, 1.0f));
    }
    for (int k = 0; k < 3; k++)
        tr->scene_center[k] = 0.5f * (scene->bounds_min[k] + scene->bounds_max[k]);
    {
        gb_vec3 ext = gb_v3(scene->bounds_max[0] - scene->bounds_min[0], scene->bounds_max[1] - scene->bounds_min[1],
                            scene->bounds_max[2] - scene->bounds_min[2]);
        tr->scene_radius = 0.5f * gb_vec3_length(ext);
    }
    /* A power of two, so that offsets stay exact scalings of the chapter's; never above 1,
     * so that scenes of a metre and more keep its constants. */
    tr->offset_scale = 1.0f;
    while (tr->offset_scale > 0x1p-60f && 0.5f * tr->offset_scale >= tr->scene_radius)
        tr->offset_scale *= 0.5f;
    st = build_emitters(tr);
    if (st)
        goto fail;

    RTCDevice dev = rtcNewDevice(NULL);
    if (!dev) {
        st = gb_errorf(GB_EMBREE, "embree: cannot create device (error %d)", (int)rtcGetDeviceError(NULL));
        goto fail;
    }
    tr->rtc_device = dev;
    rtcSetDeviceErrorFunction(dev, embree_error, NULL);
    RTCScene rs = rtcNewScene(dev);
    tr->rtc_scene = rs;
    rtcSetSceneFlags(rs, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(rs, RTC_BUILD_QUALITY_HIGH);
    /* Only non-opaque triangles pay for a filter call: an opaque scene keeps one geometry of
     * every triangle in order, as before alpha existed. */
    for (uint32_t t = 0; t < nt; t++)
        tr->num_alpha_tris += scene->materials[scene->tri_material[t]].alpha_mode != GB_ALPHA_OPAQUE;
    if (tr->num_alpha_tris == 0) {
        st = attach_triangles(tr, dev, rs, 0, NULL, nt, 0);
    } else {
        uint32_t na = tr->num_alpha_tris, no = nt - na, ko = 0, ka = 0;
        tr->geom_tri[0] = gb_malloc_array(no ? no : 1, sizeof(uint32_t));
        tr->geom_tri[1] = gb_malloc_array(na, sizeof(uint32_t));
        if (!tr->geom_tri[0] || !tr->geom_tri[1]) {
            st = gb_errorf(GB_NOMEM, "tracer: out of memory for %u triangles", nt);
            goto fail;
        }
        for (uint32_t t = 0; t < nt; t++) {
            if (scene->materials[scene->tri_material[t]].alpha_mode != GB_ALPHA_OPAQUE)
                tr->geom_tri[1][ka++] = t;
            else
                tr->geom_tri[0][ko++] = t;
        }
        st = no ? attach_triangles(tr, dev, rs, 0, tr->geom_tri[0], no, 0) : GB_OK;
        if (!st)
            st = attach_triangles(tr, dev, rs, 1, tr->geom_tri[1], na, 1);
    }
    if (st)
        goto fail;
    rtcCommitScene(rs);
    if (rtcGetDeviceError(dev) != RTC_ERROR_NONE) {
        st = gb_errorf(GB_EMBREE, "embree: BVH build failed for %s", scene->path ? scene->path : "scene");
        goto fail;
    }
    *out = tr;
    return GB_OK;
fail:
    gb_tracer_destroy(tr);
    return st;
}

void gb_tracer_destroy(gb_tracer *tr)
{
    if (!tr)
        return;
    if (tr->rtc_scene)
        rtcReleaseScene((RTCScene)tr->rtc_scene);
    if (tr->rtc_device)
        rtcReleaseDevice((RTCDevice)tr->rtc_device);
    gb_free(tr->tri_ng);
    gb_free(tr->tri_area);
    gb_free(tr->emitters);
    gb_free(tr->emitter_cdf);
    gb_free(tr->tri_pick_pdf);
    gb_free(tr->geom_tri[0]);
    gb_free(tr->geom_tri[1]);
    gb_free(tr);
}

gb_ray_hit gb_tracer_intersect(const gb_tracer *tr, gb_vec3 org, gb_vec3 dir, float tmax)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRayHit rh;
    rh.ray.org_x = org.x;
    rh.ray.org_y = org.y;
    rh.ray.org_z = org.z;
    rh.ray.tnear = 0.0f;
    rh.ray.dir_x = dir.x;
    rh.ray.dir_y = dir.y;
    rh.ray.dir_z = dir.z;
    rh.ray.time = 0.0f;
    rh.ray.tfar = tmax;
    rh.ray.mask = ~0u;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1((RTCScene)tr->rtc_scene, &ctx, &rh);
    gb_ray_hit h;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
        h.t = -1.0f;
        h.b1 = h.b2 = 0.0f;
        h.tri = 0;
    } else {
        h.t = rh.ray.tfar;
        h.b1 = rh.hit.u;
        h.b2 = rh.hit.v;
        h.tri = tr->geom_tri[0] ? tr->geom_tri[rh.hit.geomID][rh.hit.primID] : rh.hit.primID;
    }
    return h;
}

int gb_tracer_occluded(const gb_tracer *tr, gb_vec3 org, gb_vec3 dir, float tmax)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRay r;
    r.org_x = org.x;
    r.org_y = org.y;
    r.org_z = org.z;
    r.tnear = 0.0f;
    r.dir_x = dir.x;
    r.dir_y = dir.y;
    r.dir_z = dir.z;
    r.time = 0.0f;
    r.tfar = tmax;
    r.mask = ~0u;
    r.id = 0;
    r.flags = 0;
    rtcOccluded1((RTCScene)tr->rtc_scene, &ctx, &r);
    return r.tfar < 0.0f;
}

void gb_tracer_intersect16(const gb_tracer *tr, const int *valid, const gb_vec3 *org, const gb_vec3 *dir,
                           gb_ray_hit *hits)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    _Alignas(64) struct RTCRayHit16 rh;
    for (int i = 0; i < 16; i++) {
        rh.ray.org_x[i] = org[i].x;
        rh.ray.org_y[i] = org[i].y;
        rh.ray.org_z[i] = org[i].z;
        rh.ray.tnear[i] = 0.0f;
        rh.ray.dir_x[i] = dir[i].x;
        rh.ray.dir_y[i] = dir[i].y;
        rh.ray.dir_z[i] = dir[i].z;
        rh.ray.time[i] = 0.0f;
        rh.ray.tfar[i] = INFINITY;
        rh.ray.mask[i] = ~0u;
        rh.ray.id[i] = (unsigned)i;
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, (RTCScene)tr->rtc_scene, &ctx, &rh);
    for (int i = 0; i < 16; i++) {
        if (!valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
            hits[i].t = -1.0f;
            hits[i].b1 = hits[i].b2 = 0.0f;
            hits[i].tri = 0;
        } else {
            hits[i].t = rh.ray.tfar[i];
            hits[i].b1 = rh.hit.u[i];
            hits[i].b2 = rh.hit.v[i];
            hits[i].tri = tr->geom_tri[0] ? tr->geom_tri[rh.hit.geomID[i]][rh.hit.primID[i]] : rh.hit.primID[i];
        }
    }
}

static float int_as_float(int32_t i)
{
    float f;
    memcpy(&f, &i, sizeof f);
    return f;
}
static int32_t float_as_int(float f)
{
    int32_t i;
    memcpy(&i, &f, sizeof i);
    return i;
}

gb_vec3 gb_offset_ray_origin(const gb_tracer *tr, gb_vec3 p, gb_vec3 n)
{
    /* Constants of the chapter: origin() is the region near 0 where a fixed float offset is
     * used, float_scale that offset (both for a scene of unit size), int_scale the offset in
     * ulps elsewhere. */
    const float origin = tr->offset_scale / 32.0f, float_scale = tr->offset_scale / 65536.0f, int_scale = 256.0f;
    int32_t oi[3] = {(int32_t)(int_scale * n.x), (int32_t)(int_scale * n.y), (int32_t)(int_scale * n.z)};
    float pv[3] = {p.x, p.y, p.z}, nv[3] = {n.x, n.y, n.z}, r[3];
    for (int k = 0; k < 3; k++) {
        float pi = int_as_float(float_as_int(pv[k]) + ((pv[k] < 0.0f) ? -oi[k] : oi[k]));
        r[k] = fabsf(pv[k]) < origin ? pv[k] + float_scale * nv[k] : pi;
    }
    return gb_v3(r[0], r[1], r[2]);
}
