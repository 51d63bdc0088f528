/* SPDX-License-Identifier: MIT */
/* The environment light: reading its map, the lat-long mapping, evaluation and importance
 * sampling (environment.h has the convention and its formula). */
#include "scene/environment.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "stb_image.h"

#include "common/sampling.h"
#include "core/alloc.h"
#include "core/log.h"
#include "image/exr.h"

/* Largest map accepted: 8192 × 8192 texels (768 MiB of RGB floats, as much again for the
 * sampling tables); the largest HDR skies published are 16k × 8k = 2^27, which a 2-core
 * renderer has no use for at the resolutions it renders. */
#define GB_ENV_MAX_TEXELS ((size_t)1 << 26)

static float luminance3(const float *c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }

static int wrap_index(int i, int n)
{
    int m = i % n;
    return m < 0 ? m + n : m;
}

static int clamp_index(int i, int n) { return i < 0 ? 0 : (i >= n ? n - 1 : i); }

/* Largest k in [0, n) with cdf[k] <= u, for u in [0, 1) and cdf[n] = 1: a cell of positive
 * width (zero-width cells have cdf[k] = cdf[k + 1] and are passed over). */
static int cdf_find(const float *cdf, int n, float u)
{
    int lo = 0, hi = n;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (cdf[mid] <= u)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

void gb_environment_dir_to_st(gb_vec3 d, float *s, float *t)
{
    *s = 0.5f + atan2f(d.z, d.x) * GB_INV_2PI;
    *t = acosf(gb_clampf(d.y, -1.0f, 1.0f)) * GB_INV_PI;
}

gb_vec3 gb_environment_st_to_dir(float s, float t)
{
    float theta = GB_PI * t, phi = 2.0f * GB_PI * (s - 0.5f);
    float st = sinf(theta);
    return gb_v3(st * cosf(phi), cosf(theta), st * sinf(phi));
}

/* World direction → the map's frame: Ry(α)·d (environment.h). */
static gb_vec3 to_map(const gb_environment *e, gb_vec3 d)
{
    return gb_v3(d.x * e->cos_rot + d.z * e->sin_rot, d.y, -d.x * e->sin_rot + d.z * e->cos_rot);
}

/* The map's frame → world: Ry(−α)·d. */
static gb_vec3 from_map(const gb_environment *e, gb_vec3 d)
{
    return gb_v3(d.x * e->cos_rot - d.z * e->sin_rot, d.y, d.x * e->sin_rot + d.z * e->cos_rot);
}

static const float *texel(const gb_environment *e, int x, int y)
{
    return &e->rgb[3 * ((size_t)y * (size_t)e->width + (size_t)x)];
}

/* Bilinear lookup at (s, t) of the map's frame: wraps in s, clamps in t (environment.h). */
static gb_vec3 lookup(const gb_environment *e, float s, float t)
{
    float x = s * (float)e->width - 0.5f, y = t * (float)e->height - 0.5f;
    float fx = floorf(x), fy = floorf(y);
    float ax = x - fx, ay = y - fy;
    int x0 = wrap_index((int)fx, e->width), x1 = wrap_index((int)fx + 1, e->width);
    int y0 = clamp_index((int)fy, e->height), y1 = clamp_index((int)fy + 1, e->height);
    const float *p00 = texel(e, x0, y0), *p10 = texel(e, x1, y0), *p01 = texel(e, x0, y1), *p11 = texel(e, x1, y1);
    float c[3];
    for (int k = 0; k < 3; k++)
        c[k] = (p00[k] * (1.0f - ax) + p10[k] * ax) * (1.0f - ay) + (p01[k] * (1.0f - ax) + p11[k] * ax) * ay;
    return gb_v3(c[0], c[1], c[2]);
}

gb_vec3 gb_environment_eval(const gb_environment *e, gb_vec3 dir)
{
    if (!e->width)
        return gb_v3(e->color[0], e->color[1], e->color[2]);
    if (!gb_vec3_is_finite(dir))
        return gb_v3s(0.0f);
    float s, t;
    gb_environment_dir_to_st(to_map(e, dir), &s, &t);
    return lookup(e, s, t);
}

int gb_environment_sample(const gb_environment *e, float u0, float u1, gb_vec3 *dir, gb_vec3 *le, float *pdf)
{
    if (!e->width) {
        if (!(luminance3(e->color) > 0.0f))
            return 0;
        *dir = gb_sample_uniform_sphere(u0, u1);
        *le = gb_v3(e->color[0], e->color[1], e->color[2]);
        *pdf = gb_uniform_sphere_pdf();
        return 1;
    }
    if (!(e->flux > 0.0))
        return 0;
    int W = e->width, H = e->height;
    int j = cdf_find(e->row_cdf, H, u0);
    float rw = e->row_cdf[j + 1] - e->row_cdf[j];
    float fy = rw > 0.0f ? gb_clampf((u0 - e->row_cdf[j]) / rw, 0.0f, 1.0f) : 0.5f;
    const float *cc = &e->col_cdf[(size_t)j * (size_t)(W + 1)];
    int i = cdf_find(cc, W, u1);
    float cw = cc[i + 1] - cc[i];
    float fx = cw > 0.0f ? gb_clampf((u1 - cc[i]) / cw, 0.0f, 1.0f) : 0.5f;
    float s = ((float)i + fx) / (float)W, t = ((float)j + fy) / (float)H;
    float sin_t = sinf(GB_PI * t);
    float p = e->cell_pdf[(size_t)j * (size_t)W + (size_t)i];
    if (!(sin_t > 0.0f) || !(p > 0.0f))
        return 0;
    *dir = from_map(e, gb_environment_st_to_dir(s, t));
    *pdf = p / (2.0f * GB_PI * GB_PI * sin_t);
    *le = lookup(e, s, t);
    return 1;
}

float gb_environment_pdf(const gb_environment *e, gb_vec3 dir)
{
    if (!e->width)
        return gb_uniform_sphere_pdf();
    if (!(e->flux > 0.0) || !gb_vec3_is_finite(dir))
        return 0.0f;
    gb_vec3 d = to_map(e, dir);
    float s, t;
    gb_environment_dir_to_st(d, &s, &t);
    /* sin θ from the horizontal components: 1 − y² cancels near the poles. */
    float sin_t = gb_sqrtf(d.x * d.x + d.z * d.z);
    if (!(sin_t > 0.0f))
        return 0.0f;
    int i = clamp_index((int)(s * (float)e->width), e->width), j = clamp_index((int)(t * (float)e->height), e->height);
    return e->cell_pdf[(size_t)j * (size_t)e->width + (size_t)i] / (2.0f * GB_PI * GB_PI * sin_t);
}

/* The sampling tables and the flux of a map (environment.h): cell weights are the bilinear
 * lookup's mean luminance over the texel's cell, a separable [1 6 1]/8 filter of the texels
 * (wrapping in s, clamped in t as the lookup is), times sin θ of the row's centre. */
static gb_status build_distribution(gb_environment *e, const char *name)
{
    int W = e->width, H = e->height;
    size_t n = (size_t)W * (size_t)H;
    double *w = gb_malloc_array(n, sizeof(double));
    e->cell_pdf = gb_malloc_array(n, sizeof(float));
    e->row_cdf = gb_malloc_array((size_t)H + 1, sizeof(float));
    e->col_cdf = gb_malloc_array((size_t)H * ((size_t)W + 1), sizeof(float));
    if (!w || !e->cell_pdf || !e->row_cdf || !e->col_cdf) {
        gb_free(w);
        return gb_errorf(GB_NOMEM, "%s: out of memory for the environment map's sampling tables (%dx%d)", name, W,
                         H);
    }
    static const double k[3] = {0.125, 0.75, 0.125};
    double total = 0.0, flux = 0.0;
    for (int j = 0; j < H; j++) {
        double t0 = M_PI * j / H, t1 = M_PI * (j + 1) / H;
        double sin_c = sin(0.5 * (t0 + t1)), solid = 2.0 * M_PI / W * (cos(t0) - cos(t1));
        for (int i = 0; i < W; i++) {
            double l = 0.0;
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++)
                    l += k[dj + 1] * k[di + 1] *
                         luminance3(texel(e, wrap_index(i + di, W), clamp_index(j + dj, H)));
            w[(size_t)j * W + i] = l * sin_c;
            total += l * sin_c;
            flux += l * solid;
        }
    }
    e->flux = flux;
    e->row_cdf[0] = 0.0f;
    double acc = 0.0;
    for (int j = 0; j < H; j++) {
        double row = 0.0;
        float *cc = &e->col_cdf[(size_t)j * ((size_t)W + 1)];
        for (int i = 0; i < W; i++)
            row += w[(size_t)j * W + i];
        cc[0] = 0.0f;
        double racc = 0.0;
        for (int i = 0; i < W; i++) {
            racc += w[(size_t)j * W + i];
            /* A black row is never picked; its columns are left uniform. */
            cc[i + 1] = row > 0.0 ? (float)(racc / row) : (float)(i + 1) / (float)W;
            e->cell_pdf[(size_t)j * W + i] = total > 0.0 ? (float)(w[(size_t)j * W + i] * (double)n / total) : 0.0f;
        }
        cc[W] = 1.0f;
        acc += row;
        e->row_cdf[j + 1] = total > 0.0 ? (float)(acc / total) : (float)(j + 1) / (float)H;
    }
    e->row_cdf[H] = 1.0f;
    gb_free(w);
    return GB_OK;
}

static int settings_valid(const gb_env_settings *s, const char *name)
{
    float strength = (s->set & GB_ENV_SET_STRENGTH) ? s->strength : 1.0f;
    if (!(strength >= 0.0f) || !isfinite(strength)) {
        gb_errorf(GB_RANGE, "%s: environment strength %g must be finite and >= 0", name, (double)strength);
        return 0;
    }
    if (!isfinite(s->rotate_deg)) {
        gb_errorf(GB_RANGE, "%s: environment rotation must be finite", name);
        return 0;
    }
    for (int c = 0; c < 3; c++)
        if ((s->set & GB_ENV_SET_COLOR) && (!(s->color[c] >= 0.0f) || !isfinite(s->color[c]))) {
            gb_errorf(GB_RANGE, "%s: environment colour component %d (%g) must be finite and >= 0", name, c,
                      (double)s->color[c]);
            return 0;
        }
    return 1;
}

gb_status gb_environment_create(const char *name, int width, int height, const float *rgb,
                                const gb_env_settings *s, gb_environment **out)
{
    *out = NULL;
    if (!settings_valid(s, name))
        return GB_RANGE;
    if (width < 0 || height < 0 || (width == 0) != (height == 0) ||
        (size_t)width * (size_t)height > GB_ENV_MAX_TEXELS)
        return gb_errorf(GB_RANGE, "%s: environment map of %dx%d texels (at most %zu in all)", name, width, height,
                         GB_ENV_MAX_TEXELS);
    gb_environment *e = gb_calloc(1, sizeof *e);
    if (!e)
        return gb_errorf(GB_NOMEM, "%s: out of memory for the environment", name);
    e->settings = *s;
    float strength = (s->set & GB_ENV_SET_STRENGTH) ? s->strength : 1.0f;
    double a = (double)s->rotate_deg * M_PI / 180.0;
    e->cos_rot = (float)cos(a);
    e->sin_rot = (float)sin(a);
    gb_status st = GB_OK;
    if (width == 0) {
        for (int c = 0; c < 3; c++)
            e->color[c] = ((s->set & GB_ENV_SET_COLOR) ? s->color[c] : 0.0f) * strength;
        e->flux = 4.0 * M_PI * luminance3(e->color);
        *out = e;
        return GB_OK;
    }
    size_t n = (size_t)width * (size_t)height;
    e->width = width;
    e->height = height;
    e->rgb = gb_malloc_array(n, 3 * sizeof(float));
    if (!e->rgb) {
        st = gb_errorf(GB_NOMEM, "%s: out of memory for a %dx%d environment map", name, width, height);
        goto fail;
    }
    size_t negative = 0, first_neg = 0;
    for (size_t i = 0; i < 3 * n; i++) {
        float v = rgb[i];
        if (!isfinite(v)) {
            st = gb_errorf(GB_RANGE, "%s: texel (%zu, %zu) channel %c is %s: an environment map must be finite",
                           name, (i / 3) % (size_t)width, (i / 3) / (size_t)width, "RGB"[i % 3],
                           isnan(v) ? "NaN" : "infinite");
            goto fail;
        }
        if (v < 0.0f) {
            if (!negative++)
                first_neg = i;
            v = 0.0f;
        }
        e->rgb[i] = v * strength;
    }
    if (negative)
        gb_warnf("%s: %zu negative texel value(s) clamped to 0 (the first at texel (%zu, %zu))", name, negative,
                 (first_neg / 3) % (size_t)width, (first_neg / 3) / (size_t)width);
    if ((st = build_distribution(e, name)))
        goto fail;
    *out = e;
    return GB_OK;
fail:
    gb_environment_free(e);
    return st;
}

/* stb_image reads past the end of a truncated .hdr file as zeros without a word: its callbacks
 * here note when it asks for a byte beyond the end. stb refills its buffer only when it needs
 * the next byte, so a complete file never asks. */
typedef struct hdr_file {
    FILE *f;
    int past_end;
} hdr_file;

static int hdr_read(void *user, char *data, int size)
{
    hdr_file *h = user;
    size_t n = size > 0 ? fread(data, 1, (size_t)size, h->f) : 0;
    if (n == 0 && size > 0)
        h->past_end = 1;
    return (int)n;
}

static void hdr_skip(void *user, int n)
{
    hdr_file *h = user;
    if (fseek(h->f, n, SEEK_CUR) != 0)
        h->past_end = 1;
}

static int hdr_eof(void *user) { return feof(((hdr_file *)user)->f) != 0; }

static gb_status read_hdr(const char *path, int *w, int *h, float **rgb)
{
    int comp = 0;
    if (!stbi_info(path, w, h, &comp))
        return gb_errorf(GB_UNSUPPORTED, "%s: cannot read the Radiance .hdr header (%s)", path,
                         stbi_failure_reason());
    if (*w <= 0 || *h <= 0 || (size_t)*w * (size_t)*h > GB_ENV_MAX_TEXELS)
        return gb_errorf(GB_RANGE, "%s: environment map of %dx%d texels (at most %zu in all)", path, *w, *h,
                         GB_ENV_MAX_TEXELS);
    hdr_file hf = {fopen(path, "rb"), 0};
    if (!hf.f)
        return gb_errorf(GB_IO, "%s: cannot open the environment map: %s", path, strerror(errno));
    const stbi_io_callbacks io = {hdr_read, hdr_skip, hdr_eof};
    float *px = stbi_loadf_from_callbacks(&io, &hf, w, h, &comp, 3);
    fclose(hf.f);
    if (!px)
        return gb_errorf(GB_UNSUPPORTED, "%s: cannot decode the Radiance .hdr file (%s)", path,
                         stbi_failure_reason());
    if (hf.past_end) {
        stbi_image_free(px);
        return gb_errorf(GB_UNSUPPORTED, "%s: cannot decode the Radiance .hdr file (truncated: its %dx%d pixels "
                                         "end before the file does not)", path, *w, *h);
    }
    size_t n = (size_t)*w * (size_t)*h;
    *rgb = gb_malloc_array(n, 3 * sizeof(float));
    if (*rgb)
        memcpy(*rgb, px, n * 3 * sizeof(float));
    stbi_image_free(px);
    return *rgb ? GB_OK : gb_errorf(GB_NOMEM, "%s: out of memory for a %dx%d environment map", path, *w, *h);
}

/* Reads the map at path (environment.h: OpenEXR or Radiance .hdr, by their first bytes) into
 * *rgb (3 floats per texel, row 0 on top; gb_free). */
static gb_status read_map(const char *path, int *w, int *h, float **rgb)
{
    struct stat sb;
    if (stat(path, &sb) != 0)
        return gb_errorf(GB_IO, "%s: cannot open the environment map: %s", path, strerror(errno));
    if (!S_ISREG(sb.st_mode))
        return gb_errorf(GB_IO, "%s: cannot open the environment map: not a regular file", path);
    FILE *f = fopen(path, "rb");
    if (!f)
        return gb_errorf(GB_IO, "%s: cannot open the environment map: %s", path, strerror(errno));
    unsigned char magic[4] = {0, 0, 0, 0};
    size_t got = fread(magic, 1, sizeof magic, f);
    fclose(f);
    if (got == 4 && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01)
        return gb_exr_read(path, w, h, rgb); /* it names the file in its own messages */
    if (!stbi_is_hdr(path))
        return gb_errorf(GB_UNSUPPORTED, "%s: not an environment map: neither OpenEXR nor Radiance .hdr", path);
    return read_hdr(path, w, h, rgb);
}

gb_status gb_environment_load(const gb_env_settings *s, gb_environment **out)
{
    *out = NULL;
    if (!(s->set & GB_ENV_SET_MAP))
        return gb_environment_create("environment colour", 0, 0, NULL, s, out);
    int w = 0, h = 0;
    float *rgb = NULL;
    gb_status st = read_map(s->map, &w, &h, &rgb);
    if (!st)
        st = gb_environment_create(s->map, w, h, rgb, s, out);
    gb_free(rgb);
    return st;
}

gb_status gb_env_settings_merge(const gb_env_settings *base, const gb_env_settings *over, gb_env_settings *out)
{
    *out = *base;
    if (over->set & (GB_ENV_SET_MAP | GB_ENV_SET_COLOR))
        out->set &= ~(uint32_t)(GB_ENV_SET_MAP | GB_ENV_SET_COLOR);
    if (over->set & GB_ENV_SET_MAP)
        memcpy(out->map, over->map, sizeof out->map);
    if (over->set & GB_ENV_SET_COLOR)
        memcpy(out->color, over->color, sizeof out->color);
    if (over->set & GB_ENV_SET_STRENGTH)
        out->strength = over->strength;
    if (over->set & GB_ENV_SET_ROTATE)
        out->rotate_deg = over->rotate_deg;
    out->set |= over->set;
    if ((out->set & (GB_ENV_SET_STRENGTH | GB_ENV_SET_ROTATE)) && !(out->set & (GB_ENV_SET_MAP | GB_ENV_SET_COLOR)))
        return gb_errorf(GB_USAGE, "an environment strength or rotation needs an environment: --env FILE or "
                                   "--env-color R,G,B (or extras.env / extras.env_color in the scene)");
    return GB_OK;
}

void gb_environment_free(gb_environment *e)
{
    if (!e)
        return;
    gb_free(e->rgb);
    gb_free(e->cell_pdf);
    gb_free(e->row_cdf);
    gb_free(e->col_cdf);
    gb_free(e);
}
