/* SPDX-License-Identifier: MIT */
#include "cli/args.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/status.h"
#include "graph/gbgi.h"
#include "scene/scene.h"

int gb_parse_long(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (!s[0] || *end || errno || v < lo || v > hi)
        return 0;
    *out = v;
    return 1;
}

int gb_parse_bytes(const char *s, uint64_t *out)
{
    char *end = NULL;
    double v = strtod(s, &end);
    if (!s[0] || !(v > 0.0) || !isfinite(v))
        return 0;
    double mul = 1.0;
    if (*end == 'K' || *end == 'k')
        mul = 1024.0, end++;
    else if (*end == 'M' || *end == 'm')
        mul = 1024.0 * 1024.0, end++;
    else if (*end == 'G' || *end == 'g')
        mul = 1024.0 * 1024.0 * 1024.0, end++;
    if (*end || !(v * mul < 1.8e19))
        return 0;
    *out = (uint64_t)(v * mul);
    return *out > 0;
}

void gb_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; s && *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            fprintf(f, "\\%c", ch);
        else if (ch < 0x20)
            fprintf(f, "\\u%04x", ch);
        else
            fputc(ch, f);
    }
    fputc('"', f);
}

int gb_parse_gbgi_option(const char *name, const char *value, struct gb_gbgi_opts *g, char *msg, size_t msg_size)
{
    char *end = NULL;
    long v;
    if (!strcmp(name, "voxel-px")) {
        g->voxel_px = strtof(value, &end);
        if (!value[0] || *end || !(g->voxel_px > 0.0f) || !(g->voxel_px <= 4096.0f))
            goto bad_voxel;
    } else if (!strcmp(name, "gather")) {
        if (!gb_parse_long(value, 0, 1L << 20, &v))
            goto bad_gather;
        g->gather = (uint32_t)v;
    } else if (!strcmp(name, "near-specular")) {
        g->near_specular = strtof(value, &end);
        if (!value[0] || *end || !(g->near_specular >= 0.0f) || !(g->near_specular <= 1.0f))
            goto bad_near;
    } else if (!strcmp(name, "rr-depth")) {
        if (!gb_parse_long(value, 2, 1024, &v))
            goto bad_rr;
        g->rr_depth = (uint32_t)v;
    } else if (!strcmp(name, "aa")) {
        if (!gb_parse_long(value, 1, 64, &v))
            goto bad_aa;
        g->aa = (uint32_t)v;
    } else if (!strcmp(name, "round-spp")) {
        if (!gb_parse_long(value, 1, 1L << 16, &v))
            goto bad_round;
        g->round_spp = (uint32_t)v;
    } else if (!strcmp(name, "mem-budget")) {
        if (!gb_parse_bytes(value, &g->mem_budget))
            goto bad_mem;
    } else if (!strcmp(name, "progressive")) {
        g->progressive = 1;
    } else if (!strcmp(name, "resume")) {
        g->resume = 1;
    } else if (!strcmp(name, "device")) {
        g->device = value;
    } else if (!strcmp(name, "graph-host")) {
        g->host_only = 1;
    } else if (!strcmp(name, "exact-gather")) {
        g->exact_gather = 1;
    } else if (!strcmp(name, "sharp-indirect")) {
        g->sharp_indirect = 1;
    } else if (!strcmp(name, "no-indirect-ring")) {
        g->no_ring = 1;
    } else if (!strcmp(name, "glossy-voxels")) {
        g->glossy_voxels = 1;
    } else if (!strcmp(name, "voxel-refine")) {
        if (!gb_parse_long(value, 0, 4, &v))
            goto bad_refine;
        g->refine = (uint32_t)v;
    } else if (!strcmp(name, "voxel-filter")) {
        if (strcmp(value, "box") && strcmp(value, "tent"))
            goto bad_filter;
        g->box_filter = !strcmp(value, "box");
    } else {
        return 0;
    }
    return 1;
bad_voxel:
    snprintf(msg, msg_size, "--voxel-px must be a number in (0, 4096], not '%s'", value);
    return -1;
bad_gather:
    snprintf(msg, msg_size, "--gather must be an integer in [0, 1048576], not '%s'", value);
    return -1;
bad_near:
    snprintf(msg, msg_size, "--near-specular must be a GGX alpha in [0, 1], not '%s'", value);
    return -1;
bad_rr:
    snprintf(msg, msg_size, "--rr-depth must be an integer in [2, 1024], not '%s'", value);
    return -1;
bad_aa:
    snprintf(msg, msg_size, "--aa must be an integer in [1, 64], not '%s'", value);
    return -1;
bad_refine:
    snprintf(msg, msg_size, "--voxel-refine must be an integer in [0, 4], not '%s'", value);
    return -1;
bad_filter:
    snprintf(msg, msg_size, "--voxel-filter must be box or tent, not '%s'", value);
    return -1;
bad_round:
    snprintf(msg, msg_size, "--round-spp must be an integer in [1, 65536], not '%s'", value);
    return -1;
bad_mem:
    snprintf(msg, msg_size, "--mem-budget must be a positive size in bytes (K, M, G suffixes), not '%s'", value);
    return -1;
}

/* A finite float (>= 0 unless signed) that is the whole of s; end is where parsing stopped. */
static int parse_float(const char *s, int is_signed, float *out, char **end)
{
    errno = 0;
    double v = strtod(s, end);
    if (*end == s || errno || !isfinite(v) || fabs(v) > 1e30 || (!is_signed && !(v >= 0.0)))
        return 0;
    *out = (float)v;
    return 1;
}

int gb_parse_env_option(const char *name, const char *value, struct gb_env_settings *e, char *msg, size_t msg_size)
{
    char *end = NULL;
    if (!strcmp(name, "env")) {
        size_t n = strlen(value);
        if (n == 0 || n >= sizeof e->map) {
            snprintf(msg, msg_size, "--env needs a file name (at most %d bytes), not '%s'", GB_ENV_PATH_MAX - 1, value);
            return 0;
        }
        memcpy(e->map, value, n + 1);
        e->set |= GB_ENV_SET_MAP;
    } else if (!strcmp(name, "env-color")) {
        const char *p = value;
        for (int k = 0; k < 3; k++) {
            if (!parse_float(p, 0, &e->color[k], &end) || *end != (k < 2 ? ',' : '\0')) {
                snprintf(msg, msg_size, "--env-color must be R,G,B: three finite numbers >= 0, not '%s'", value);
                return 0;
            }
            p = end + 1;
        }
        e->set |= GB_ENV_SET_COLOR;
    } else if (!strcmp(name, "env-strength")) {
        if (!parse_float(value, 0, &e->strength, &end) || *end) {
            snprintf(msg, msg_size, "--env-strength must be a finite number >= 0, not '%s'", value);
            return 0;
        }
        e->set |= GB_ENV_SET_STRENGTH;
    } else {
        if (!parse_float(value, 1, &e->rotate_deg, &end) || *end) {
            snprintf(msg, msg_size, "--env-rotate must be a finite number of degrees, not '%s'", value);
            return 0;
        }
        e->set |= GB_ENV_SET_ROTATE;
    }
    return 1;
}

int gb_usage_error(const char *cmd, const char *usage, const char *fmt, const char *arg)
{
    fprintf(stderr, "%s: ", cmd);
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\n%s", usage);
    return GB_USAGE;
}
