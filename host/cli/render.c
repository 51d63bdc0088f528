/* SPDX-License-Identifier: MIT */
/* gbgi render: load a scene (or the built-in Cornell box), render it, write EXR/PNG/stats. */
#include <getopt.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/alloc.h"
#include "core/file.h"
#include "core/log.h"
#include "core/progress.h"
#include "cl/device.h"
#include "dist/dist.h"
#include "image/exr.h"
#include "image/film.h"
#include "image/png.h"
#include "scene/environment.h"
#include "scene/scene.h"
#include "graph/gbgi.h"
#include "trace/render.h"
#include "trace/tracer.h"

static const char usage_text[] =
    "usage: gbgi render [SCENE.gltf|SCENE.glb] -o OUT.exr [options]\n"
    "  -o, --output OUT.exr   image to write (float RGB, ZIP)\n"
    "      --png OUT.png      also write an sRGB preview\n"
    "      --spp N            samples per pixel (default 64; with --time an upper bound)\n"
    "      --time SECONDS     render for this long instead of a fixed spp\n"
    "      --width W          image width  (default: scene extras, else 256)\n"
    "      --height H         image height (default: scene extras, else from the aspect ratio)\n"
    "      --max-depth D      path segments including the camera ray (default: scene extras, else 32)\n"
    "      --seed S           random seed (default 0)\n"
    "      --threads N        host threads (default: all cores; under MPI the node's cores shared\n"
    "                         among its ranks)\n"
    "      --camera N         which camera of the scene (default 0)\n"
    "      --light-units U    KHR_lights_punctual intensity as photometric (the glTF spec: point and\n"
    "                         spot in candela, directional in lux, over 683 lm/W) or radiometric\n"
    "                         (W/sr, W/m²); default: the scene's extras.light_units, else photometric\n"
    "      --stats OUT.json   write render statistics as one JSON object\n"
    "      --quiet            no progress line or summary\n"
    "      --mode pt|gbgi     integrator (default gbgi)\n"
    "      --emit-rays K      K camera rays per camera sample for the emission it sees directly, K-1\n"
    "                         of them looking for nothing else (default: 4 for gbgi, 1 for pt)\n"
    "      --env FILE         environment light: an equirectangular (lat-long) map, OpenEXR or Radiance\n"
    "                         .hdr, as Cycles' Environment Texture through Blender's glTF axes: row 0\n"
    "                         is up (+Y), the centre column looks along +X, a quarter right of it +Z\n"
    "                         (default: scenes[0].extras.env, relative to the scene's folder)\n"
    "      --env-color R,G,B  a constant environment radiance instead (extras.env_color)\n"
    "      --env-strength S   multiplies the environment (default 1; extras.env_strength)\n"
    "      --env-rotate DEG   turns it about the up axis as a Z rotation of Blender's Mapping node on\n"
    "                         its vector does (default 0; extras.env_rotate)\n"
    "gbgi options:\n"
    "      --voxel-px P       a voxel covers about P pixels at its distance (default: 2 from 64 spp\n"
    "                         on, 2*(64/spp)^(1/6) below it, 4 at 1 spp; with --time by the spp so far)\n"
    "      --gather M         at most M voxel samples per glossy pixel sample, 0 = all (default 8)\n"
    "      --rr-depth N       record continuations play Russian roulette from path depth N (default 2)\n"
    "      --aa K             K camera samples per path sample, K-1 of them only gather (default 1)\n"
    "      --near-specular A  GGX alpha below which a vertex is traced through, not voxelised (0.15)\n"
    "      --mem-budget BYTES memory a round may use (default: 1/4 of host memory); K, M, G suffixes\n"
    "      --round-spp N      samples per pixel per round (default: what the budget holds, at most\n"
    "                         a 1 GiB working set unless that is under 16 spp; rounds split evenly)\n"
    "      --progressive      shrink voxels from round to round (consistent)\n"
    "      --resume           continue from OUT.exr.ckpt, written after every round (under MPI after\n"
    "                         every step of one round per rank; any rank count resumes it)\n"
    "      --device SPEC      OpenCL device (P:D, name substring, cpu, gpu; or GBGI_DEVICE; under MPI\n"
    "                         by default GPU number (local rank mod GPUs) of the rank's node)\n"
    "      --graph-host       run the graph stages with the host reference instead of OpenCL\n"
    "      --exact-gather     Lambertian pixels too gather voxel samples one by one (no irradiance vector)\n"
    "      --glossy-voxels    voxelise mostly glossy vertices (metals) above --near-specular too;\n"
    "                         by default they continue the chain as near-specular ones do\n"
    "      --sharp-indirect   the indirect part of the irradiance vectors from the voxel alone, not its\n"
    "                         3x3x3 neighbourhood\n"
    "      --no-indirect-ring that part from the 3x3x3 neighbourhood only: by default the ring of\n"
    "                         voxels around it (5x5x5) joins where its light agrees within the noise\n"
    "      --voxel-filter F   irradiance at a pixel sample: tent (trilinear over the 8 voxels around it,\n"
    "                         default) or box (its own voxel's)\n"
    "      --voxel-refine L   a voxel whose records disagree about the light (lit on one side, dark\n"
    "                         on the other: thin walls, shadow edges) splits into voxels L levels\n"
    "                         finer, 0 = never (default 2)\n"
    "With no SCENE the built-in Cornell box is rendered.\n"
    "Under mpirun or srun (--mpi=pmix) the ranks share one render (the same bytes as one process);\n"
    "rank 0 writes the outputs and the checkpoint.\n";

typedef struct render_args {
    const char *scene_path;
    const char *out_exr;
    const char *out_png;
    const char *out_stats;
    long spp, width, height, max_depth, threads, camera, emit_rays;
    double time_limit;
    uint64_t seed;
    int quiet;
    int mode_gbgi;
    int help;
    gb_scene_opts scene;
    gb_env_settings env; /* the --env* options (GB_ENV_SET_* for those given) */
    gb_gbgi_opts g;
} render_args;

/* A usage error: the message, then this command's usage (exit code 2). */
#define usage_error(fmt, arg) ((gb_status)gb_usage_error("gbgi render", usage_text, (fmt), (arg)))

static gb_status parse_args(int argc, char **argv, render_args *a)
{
    enum { O_PNG = 256, O_SPP, O_TIME, O_WIDTH, O_HEIGHT, O_DEPTH, O_SEED, O_THREADS, O_CAMERA, O_STATS, O_QUIET,
           O_MODE, O_VOXEL_PX, O_GATHER, O_MEM, O_ROUND_SPP, O_PROGRESSIVE, O_RESUME, O_DEVICE, O_GRAPH_HOST, O_EXACT_GATHER, O_SHARP, O_NO_RING, O_GLOSSY, O_RR_DEPTH, O_AA, O_EMIT, O_NEAR, O_FILTER, O_REFINE,
           O_LIGHT_UNITS, O_ENV, O_ENV_COLOR, O_ENV_STRENGTH, O_ENV_ROTATE };
    static const struct option opts[] = {
        {"output", required_argument, 0, 'o'},   {"png", required_argument, 0, O_PNG},
        {"spp", required_argument, 0, O_SPP},    {"time", required_argument, 0, O_TIME},
        {"width", required_argument, 0, O_WIDTH}, {"height", required_argument, 0, O_HEIGHT},
        {"max-depth", required_argument, 0, O_DEPTH}, {"seed", required_argument, 0, O_SEED},
        {"threads", required_argument, 0, O_THREADS}, {"camera", required_argument, 0, O_CAMERA},
        {"stats", required_argument, 0, O_STATS}, {"quiet", no_argument, 0, O_QUIET},
        {"mode", required_argument, 0, O_MODE},  {"voxel-px", required_argument, 0, O_VOXEL_PX},
        {"gather", required_argument, 0, O_GATHER}, {"mem-budget", required_argument, 0, O_MEM},
        {"round-spp", required_argument, 0, O_ROUND_SPP}, {"progressive", no_argument, 0, O_PROGRESSIVE},
        {"resume", no_argument, 0, O_RESUME},    {"device", required_argument, 0, O_DEVICE},
        {"graph-host", no_argument, 0, O_GRAPH_HOST}, {"exact-gather", no_argument, 0, O_EXACT_GATHER},
        {"rr-depth", required_argument, 0, O_RR_DEPTH}, {"aa", required_argument, 0, O_AA}, {"emit-rays", required_argument, 0, O_EMIT},
        {"sharp-indirect", no_argument, 0, O_SHARP},
        {"no-indirect-ring", no_argument, 0, O_NO_RING}, {"glossy-voxels", no_argument, 0, O_GLOSSY}, {"near-specular", required_argument, 0, O_NEAR},
        {"voxel-filter", required_argument, 0, O_FILTER}, {"voxel-refine", required_argument, 0, O_REFINE},
        {"light-units", required_argument, 0, O_LIGHT_UNITS},
        {"env", required_argument, 0, O_ENV}, {"env-color", required_argument, 0, O_ENV_COLOR},
        {"env-strength", required_argument, 0, O_ENV_STRENGTH}, {"env-rotate", required_argument, 0, O_ENV_ROTATE},
        {"help", no_argument, 0, 'h'},           {0, 0, 0, 0}};
    memset(a, 0, sizeof *a);
    gb_gbgi_opts_default(&a->g);
    a->mode_gbgi = 1; /* gbgi reaches pt's error sooner on every suite scene (docs/MEASUREMENTS.md, commit e200159) */
    a->spp = -1;
    a->width = a->height = a->max_depth = -1;
    optind = 0; /* glibc: full re-initialisation, so the command can be parsed more than once */
    opterr = 0;
    int c, li = 0;
    while ((c = getopt_long(argc, argv, ":o:h", opts, &li)) != -1) {
        long v;
        char *end = NULL;
        switch (c) {
        case 'o': a->out_exr = optarg; break;
        case O_PNG: a->out_png = optarg; break;
        case O_STATS: a->out_stats = optarg; break;
        case O_QUIET: a->quiet = 1; break;
        case O_EMIT:
            if (!gb_parse_long(optarg, 1, GB_EMIT_RAYS_MAX, &a->emit_rays))
                return usage_error("--emit-rays must be an integer in [1, 256], not '%s'", optarg);
            break;
        case O_SPP:
            if (!gb_parse_long(optarg, 1, 1L << 24, &a->spp))
                return usage_error("--spp must be an integer in [1, 16777216], not '%s'", optarg);
            break;
        case O_TIME:
            a->time_limit = strtod(optarg, &end);
            if (!optarg[0] || *end || !(a->time_limit > 0.0) || !isfinite(a->time_limit))
                return usage_error("--time must be a positive number of seconds, not '%s'", optarg);
            break;
        case O_WIDTH:
            if (!gb_parse_long(optarg, 1, 16384, &a->width))
                return usage_error("--width must be an integer in [1, 16384], not '%s'", optarg);
            break;
        case O_HEIGHT:
            if (!gb_parse_long(optarg, 1, 16384, &a->height))
                return usage_error("--height must be an integer in [1, 16384], not '%s'", optarg);
            break;
        case O_DEPTH:
            if (!gb_parse_long(optarg, 1, 1024, &a->max_depth))
                return usage_error("--max-depth must be an integer in [1, 1024], not '%s'", optarg);
            break;
        case O_SEED: {
            unsigned long long s = strtoull(optarg, &end, 10);
            if (!optarg[0] || *end || optarg[0] == '-')
                return usage_error("--seed must be a non-negative integer, not '%s'", optarg);
            a->seed = (uint64_t)s;
            break;
        }
        case O_THREADS:
            if (!gb_parse_long(optarg, 1, 1024, &v))
                return usage_error("--threads must be an integer in [1, 1024], not '%s'", optarg);
            a->threads = v;
            break;
        case O_CAMERA:
            if (!gb_parse_long(optarg, 0, INT_MAX, &a->camera))
                return usage_error("--camera must be a non-negative integer, not '%s'", optarg);
            break;
        case O_LIGHT_UNITS:
            if (!strcmp(optarg, "photometric"))
                a->scene.light_units = GB_LIGHT_UNITS_PHOTOMETRIC;
            else if (!strcmp(optarg, "radiometric"))
                a->scene.light_units = GB_LIGHT_UNITS_RADIOMETRIC;
            else
                return usage_error("--light-units must be photometric or radiometric, not '%s'", optarg);
            break;
        case O_ENV:
        case O_ENV_COLOR:
        case O_ENV_STRENGTH:
        case O_ENV_ROTATE: {
            char msg[192];
            if (!gb_parse_env_option(opts[li].name, optarg, &a->env, msg, sizeof msg))
                return usage_error("%s", msg);
            break;
        }
        case O_MODE:
            if (!strcmp(optarg, "pt"))
                a->mode_gbgi = 0;
            else if (!strcmp(optarg, "gbgi"))
                a->mode_gbgi = 1;
            else
                return usage_error("--mode must be pt or gbgi, not '%s'", optarg);
            break;
        case O_VOXEL_PX:
        case O_GATHER:
        case O_MEM:
        case O_ROUND_SPP:
        case O_PROGRESSIVE:
        case O_RESUME:
        case O_DEVICE:
        case O_RR_DEPTH:
        case O_AA:
        case O_NEAR:
        case O_FILTER:
        case O_REFINE:
        case O_GRAPH_HOST:
        case O_SHARP:
        case O_NO_RING:
        case O_GLOSSY:
        case O_EXACT_GATHER: {
            char msg[192];
            if (gb_parse_gbgi_option(opts[li].name, optarg, &a->g, msg, sizeof msg) < 0)
                return usage_error("%s", msg);
            break;
        }
        case 'h':
            fputs(usage_text, stdout);
            a->help = 1;
            return GB_OK;
        case ':': return usage_error("option '%s' needs a value", argv[optind - 1]);
        default: return usage_error("unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind < argc)
        a->scene_path = argv[optind++];
    if (optind < argc)
        return usage_error("unexpected argument '%s'", argv[optind]);
    if (!a->out_exr && !a->help)
        return usage_error("%s", "an output file is required (-o OUT.exr)");
    if ((a->env.set & GB_ENV_SET_MAP) && (a->env.set & GB_ENV_SET_COLOR))
        return usage_error("%s", "--env and --env-color exclude each other");
    return GB_OK;
}

/* The stats JSON's "environment": null, or what lit the scene and how often NEE picks it. */
static void write_env_stats(FILE *f, const gb_tracer *tr)
{
    const gb_environment *e = tr->env;
    fprintf(f, ", \"environment\": ");
    if (!e) {
        fprintf(f, "null");
        return;
    }
    fprintf(f, "{\"map\": ");
    if (e->settings.set & GB_ENV_SET_MAP) {
        gb_json_string(f, e->settings.map);
        fprintf(f, ", \"width\": %d, \"height\": %d", e->width, e->height);
    } else {
        fprintf(f, "null, \"color\": [%g, %g, %g]", (double)e->settings.color[0], (double)e->settings.color[1],
                (double)e->settings.color[2]);
    }
    fprintf(f, ", \"strength\": %g, \"rotate_deg\": %g, \"nee_pick\": %.6f}",
            (double)((e->settings.set & GB_ENV_SET_STRENGTH) ? e->settings.strength : 1.0f),
            (double)e->settings.rotate_deg, (double)tr->env_pick);
}

static gb_status write_stats(const char *path, const char *integrator, const gb_tracer *tr, const gb_render_opts *o,
                             const gb_render_stats *rs, double seconds, const gb_gbgi_stats *gs)
{
    const gb_scene *sc = tr->scene;
    char tmp[4096];
    FILE *f = NULL;
    gb_status st = gb_file_create_tmp(path, tmp, sizeof tmp, &f);
    if (st)
        return st;
    fprintf(f, "{\"integrator\": ");
    gb_json_string(f, integrator);
    fprintf(f, ", \"scene\": ");
    gb_json_string(f, sc->path);
    fprintf(f, ", \"width\": %d, \"height\": %d, \"spp\": %u, \"seed\": %" PRIu64 ", \"threads\": %d", o->width,
            o->height, rs->spp, o->seed, o->threads);
    fprintf(f, ", \"ranks\": %d", gb_dist_size());
    fprintf(f, ", \"max_depth\": %d, \"seconds\": %.6f, \"render_seconds\": %.6f", o->max_depth, seconds, rs->seconds);
    fprintf(f, ", \"rays\": %" PRIu64 ", \"rays_per_second\": %.1f", rs->rays,
            rs->seconds > 0.0 ? (double)rs->rays / rs->seconds : 0.0);
    fprintf(f, ", \"samples_per_second\": %.1f",
            rs->seconds > 0.0 ? (double)rs->spp * o->width * o->height / rs->seconds : 0.0);
    fprintf(f, ", \"triangles\": %u, \"nonfinite_samples\": %" PRIu64, sc->num_triangles, rs->nonfinite);
    write_env_stats(f, tr);
    if (gs) {
        static const char *const stage_names[GB_STAGE_COUNT] = {"pass1", "upload", "voxels", "edges",
                                                                "csr",   "transfer", "gather", "film"};
        fprintf(f, ", \"device\": ");
        gb_json_string(f, gs->device);
        fprintf(f,
                ", \"rounds\": %u, \"records\": %" PRIu64 ", \"bytes_per_record\": %u, \"voxels\": %" PRIu64
                ", \"nodes\": %" PRIu64 ", \"edges\": %" PRIu64 ", \"slices\": %u",
                gs->rounds, gs->records, gs->bytes_per_record, gs->voxels, gs->nodes, gs->edges, gs->slices);
        fprintf(f, ", \"peak_device_bytes\": %" PRIu64 ", \"peak_host_bytes\": %" PRIu64, gs->peak_device_bytes,
                gs->peak_host_bytes);
        fprintf(f, ", \"device_setup_seconds\": %.6f", gs->build_seconds);
        fprintf(f, ", \"wait_seconds\": %.6f, \"reduce_seconds\": %.6f", gs->wait_seconds, gs->reduce_seconds);
        fprintf(f, ", \"stage_seconds\": {");
        for (int i = 0; i < GB_STAGE_COUNT; i++)
            fprintf(f, "%s\"%s\": %.6f", i ? ", " : "", stage_names[i], gs->stage[i]);
        fprintf(f, "}");
    }
    fprintf(f, "}\n");
    return gb_file_close_commit(f, tmp, path);
}

gb_status gb_cmd_render(int argc, char **argv)
{
    double t_start = gb_time_now();
    render_args a;
    gb_status st = parse_args(argc, argv, &a);
    if (st || a.help)
        return st;
    if (a.quiet && gb_log_get_level() > GB_LOG_WARN) /* MPI ranks but 0 log errors only */
        gb_log_set_level(GB_LOG_WARN);
    /* Under MPI rank 0 alone touches the outputs and the checkpoint (the other ranks' nodes
     * need not share its file system), and the job agrees on the setup before it renders, so
     * that a fault on any rank stops them all. */
    const int rank = gb_dist_rank();

    gb_scene *scene = NULL;
    gb_tracer *tracer = NULL;
    gb_film film = {0};
    float *rgb = NULL;
    gb_render_opts o = {0};
    gb_render_stats rs = {0};
    gb_gbgi_stats gs = {0};
    const char *integrator = a.mode_gbgi ? "gbgi" : "pt";
    char ckpt[4096], device[64];

    /* Fail on unwritable outputs before the render, not after it. */
    if (rank == 0 && (st = gb_file_check_writable(a.out_exr)))
        goto setup;
    if (rank == 0 && a.out_png && (st = gb_file_check_writable(a.out_png)))
        goto setup;
    if (rank == 0 && a.out_stats && (st = gb_file_check_writable(a.out_stats)))
        goto setup;
    if (a.mode_gbgi && !a.g.host_only && gb_dist_local_size() > 1) {
        /* One device per rank of a node (issue 24); --device or GBGI_DEVICE overrides. */
        if ((st = gb_cl_device_rank_spec(a.g.device, (unsigned)gb_dist_local_rank(), device, sizeof device)))
            goto setup;
        a.g.device = device[0] ? device : NULL;
    }

    st = a.scene_path ? gb_scene_load(a.scene_path, &a.scene, &scene) : gb_scene_cornell(&scene);
    if (st)
        goto setup;
    {
        /* The environment: the scene's extras, each field overridden by its option. */
        gb_env_settings env;
        if ((st = gb_env_settings_merge(&scene->env_extras, &a.env, &env)))
            goto setup;
        if ((env.set & (GB_ENV_SET_MAP | GB_ENV_SET_COLOR)) && (st = gb_environment_load(&env, &scene->env)))
            goto setup;
    }

    o.seed = a.seed;
    o.threads = a.threads > 0 ? (int)a.threads : gb_dist_default_threads();
    o.camera = (int)a.camera;
    o.quiet = a.quiet || rank != 0;
    o.emit_rays = (uint32_t)a.emit_rays; /* 0: the integrator's default */
    o.time_limit = a.time_limit;
    o.spp = a.spp > 0 ? (uint32_t)a.spp : (a.time_limit > 0.0 ? 0u : 64u);
    o.max_depth = a.max_depth > 0 ? (int)a.max_depth : (scene->max_depth > 0 ? scene->max_depth : 32);
    if ((uint32_t)o.camera >= scene->num_cameras) {
        st = gb_errorf(GB_USAGE, "%s: --camera %d: the scene has %u camera(s)", scene->path, o.camera,
                       scene->num_cameras);
        goto setup;
    }
    {
        float aspect = scene->cameras[o.camera].aspect;
        o.width = a.width > 0 ? (int)a.width : (scene->width > 0 ? scene->width : 256);
        if (a.height > 0)
            o.height = (int)a.height;
        else if (scene->height > 0 && a.width <= 0)
            o.height = scene->height;
        else if (aspect > 0.0f)
            o.height = (int)fmaxf(1.0f, roundf((float)o.width / aspect));
        else
            o.height = o.width;
    }

    {
        /* Camera-relative coordinates (see gb_scene_recenter). */
        float origin[3];
        memcpy(origin, scene->cameras[o.camera].origin, sizeof origin);
        gb_scene_recenter(scene, origin);
    }
    if ((st = gb_tracer_create(scene, &tracer)))
        goto setup;
    if (tracer->num_emitters == 0)
        gb_warnf("%s: the scene has no emitter and no environment: the image will be black", scene->path);
    if ((st = gb_film_init(&film, o.width, o.height)))
        goto setup;
    snprintf(ckpt, sizeof ckpt, "%s.ckpt", a.out_exr);
    if (a.mode_gbgi && a.g.resume && rank == 0 && access(ckpt, R_OK) != 0)
        st = gb_errorf(GB_IO, "%s: no checkpoint to resume from", ckpt);
    else if (!a.mode_gbgi && a.g.resume)
        st = gb_errorf(GB_USAGE, "--resume needs --mode gbgi (pt renders are not checkpointed)");
setup:
    if ((st = gb_dist_agree(st)))
        goto done;
    if (a.mode_gbgi) {
        a.g.checkpoint = rank == 0 ? ckpt : NULL;
        st = gb_gbgi_render(tracer, &o, &a.g, &film, &rs, &gs);
    } else {
        st = gb_pt_render(tracer, &o, &film, &rs);
    }
    /* Interrupted: keep going to write the image of what was finished, then report it. */
    gb_status interrupted = st == GB_INTERRUPTED ? st : GB_OK;
    if (interrupted)
        st = GB_OK;
    if (st)
        goto done;
    if (rank != 0) {
        st = interrupted;
        goto done;
    }

    rgb = gb_malloc_array((size_t)o.width * o.height * 3, sizeof(float));
    if (!rgb) {
        st = gb_errorf(GB_NOMEM, "out of memory for the output image");
        goto done;
    }
    gb_film_resolve(&film, rgb);
    double seconds = gb_time_now() - t_start;
    char seed_text[32];
    snprintf(seed_text, sizeof seed_text, "%" PRIu64, o.seed);
    gb_exr_attr attrs[] = {
        {"gbgi:integrator", GB_ATTR_STRING, integrator, 0, 0.0f},
        {"gbgi:scene", GB_ATTR_STRING, scene->path, 0, 0.0f},
        {"gbgi:spp", GB_ATTR_INT, NULL, (int)rs.spp, 0.0f},
        {"gbgi:seed", GB_ATTR_STRING, seed_text, 0, 0.0f},
        {"gbgi:seconds", GB_ATTR_FLOAT, NULL, 0, (float)seconds},
        {"gbgi:max_depth", GB_ATTR_INT, NULL, o.max_depth, 0.0f},
    };
    if ((st = gb_exr_write(a.out_exr, o.width, o.height, rgb, attrs, (int)(sizeof attrs / sizeof attrs[0]))))
        goto done;
    if (a.out_png && (st = gb_png_write(a.out_png, o.width, o.height, rgb)))
        goto done;
    seconds = gb_time_now() - t_start;
    if (a.out_stats && (st = write_stats(a.out_stats, integrator, tracer, &o, &rs, seconds, a.mode_gbgi ? &gs : NULL)))
        goto done;
    if (!a.quiet)
        fprintf(stderr, "gbgi: %s %dx%d, %u spp, %.2f s (render %.2f s), %.2f Mrays/s, %.2f Msamples/s -> %s\n",
                integrator, o.width, o.height, rs.spp, seconds, rs.seconds,
                rs.seconds > 0 ? 1e-6 * (double)rs.rays / rs.seconds : 0.0,
                rs.seconds > 0 ? 1e-6 * (double)rs.spp * o.width * o.height / rs.seconds : 0.0, a.out_exr);
    if (rs.nonfinite)
        gb_warnf("%" PRIu64 " non-finite samples were dropped", rs.nonfinite);
    if (interrupted) {
        gb_warnf("interrupted after %u spp: %s holds what was finished%s", rs.spp, a.out_exr,
                 a.mode_gbgi ? " (continue with --resume)" : "");
        st = interrupted;
    }
done:
    gb_free(rgb);
    gb_film_cleanup(&film);
    gb_tracer_destroy(tracer);
    gb_scene_free(scene);
    return st;
}
