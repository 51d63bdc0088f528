/* SPDX-License-Identifier: MIT */
/* One render across MPI ranks (issue 24), as a user runs it: `mpiexec -n 2 gbgi render ...`
 * against the same command in one process, byte for byte, for pt and gbgi; a device that runs
 * out of memory; a rank killed mid-render and --resume with another rank count. Skipped with a
 * message where gbgi was built without MPI or no launcher was found, unless GBGI_REQUIRE_MPI=1
 * (.ci/run sets it), when that is a failure. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/file.h"
#include "dist/dist.h"
#include "image/exr.h"
#include "support/cli_run.h"

#define run gb_test_run
#define slurp gb_test_slurp
#define exists gb_test_exists

/* Every test starts with this: MPI missing is a skip with the reason, or a failure when
 * GBGI_REQUIRE_MPI=1. */
#define MPI_READY()                                                                                                \
    do {                                                                                                           \
        const char *why_ = mpi_missing();                                                                          \
        if (why_) {                                                                                                \
            const char *req_ = getenv("GBGI_REQUIRE_MPI");                                                         \
            if (req_ && strcmp(req_, "1") == 0)                                                                    \
                fail_msg("GBGI_REQUIRE_MPI=1 but %s", why_);                                                       \
            fprintf(stderr, "skip: %s\n", why_);                                                                   \
            skip();                                                                                                \
        }                                                                                                          \
    } while (0)

static const char *mpi_missing(void)
{
    if (!gb_dist_built())
        return "gbgi was built without MPI (GB_MPI=OFF, or CMake found none: apt-get install openmpi-bin "
               "libopenmpi-dev)";
    const char *l = getenv("GBGI_MPIEXEC");
    if (!l || !*l)
        return "CMake found no MPI launcher (mpiexec)";
    return NULL;
}

/* How the launcher is started: the asan preset's LeakSanitizer unwinds the ranks' allocations
 * the slow, complete way, so that Open MPI's leaks at exit reach its libraries, which
 * tests/lsan.supp names (its fast unwinder stops in frames without frame pointers). */
#define LAUNCH "env ASAN_OPTIONS=\"$ASAN_OPTIONS:fast_unwind_on_malloc=0\" %s"

/* Runs "LAUNCHER -n NP gbgi ARGS" in the test folder with stdout and stderr to OUT; returns
 * its exit code (-1 when it did not exit normally). A stuck job is a failure, not a hang. */
static int mpi_run(int np, const char *args, const char *out)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "cd %s && timeout -k 10 300 " LAUNCH " -n %d %s %s > %s 2>&1", gb_test_dir,
             getenv("GBGI_MPIEXEC"), np, gb_test_binary(), args, out ? out : "/dev/null");
    int rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

static char *path_of(const char *name)
{
    static char paths[2][512];
    static int k;
    k ^= 1;
    snprintf(paths[k], sizeof paths[k], "%s/%s", gb_test_dir, name);
    return paths[k];
}

/* 1 when the two files of the test folder hold the same bytes. */
static int same_bytes(const char *a, const char *b)
{
    char *da = NULL, *db = NULL;
    size_t na = 0, nb = 0;
    int same = gb_file_read_all(path_of(a), &da, &na) == GB_OK && gb_file_read_all(path_of(b), &db, &nb) == GB_OK &&
               na == nb && memcmp(da, db, na) == 0;
    gb_free(da);
    gb_free(db);
    return same;
}

/* The two images' pixels bit for bit (their headers differ in gbgi:seconds). */
static void assert_same_pixels(const char *a, const char *b)
{
    float *pa = NULL, *pb = NULL;
    int wa = 0, ha = 0, wb = 0, hb = 0;
    assert_int_equal(gb_exr_read(path_of(a), &wa, &ha, &pa), GB_OK);
    assert_int_equal(gb_exr_read(path_of(b), &wb, &hb, &pb), GB_OK);
    assert_int_equal(wa, wb);
    assert_int_equal(ha, hb);
    assert_memory_equal(pa, pb, (size_t)wa * ha * 3 * sizeof(float));
    gb_free(pa);
    gb_free(pb);
}

/* The spp of a film checkpoint: the uint64 after "GBGIFILM", version, width and height
 * (host/image/film.c). */
static uint64_t checkpoint_spp(const char *name)
{
    char *d = NULL;
    size_t n = 0;
    uint64_t spp = UINT64_MAX;
    if (gb_file_read_all(path_of(name), &d, &n) == GB_OK && n >= 28 && memcmp(d, "GBGIFILM", 8) == 0)
        memcpy(&spp, d + 20, sizeof spp);
    gb_free(d);
    return spp;
}

static void assert_contains(const char *file, const char *text)
{
    char *s = slurp(file);
    assert_non_null(s);
    if (!strstr(s, text))
        fail_msg("%s does not contain '%s':\n%s", file, text, s);
    free(s);
}

static void assert_lacks(const char *file, const char *text)
{
    char *s = slurp(file);
    assert_non_null(s);
    if (strstr(s, text))
        fail_msg("%s contains '%s':\n%s", file, text, s);
    free(s);
}

#define SCENE GB_SOURCE_DIR "/scenes/suite/bleeding.gltf"

/* Renders ARGS in one process (NAME1.exr and .json) and with 2 ranks (NAME2.exr, .json and
 * the log NAME2.txt): both succeed with the same pixels, for gbgi (ckpt) the same film sums
 * too (the checkpoint after the last round, the same bytes), and "ranks": 2 in the second's
 * stats proves one job of two ranks rendered it (two independent renders would also agree). */
static void render_one_and_two(const char *args, const char *name, int ckpt)
{
    char cmd[1024], a[64], b[64];
    snprintf(cmd, sizeof cmd, "%s -o %s1.exr --stats %s1.json", args, name, name);
    assert_int_equal(run(cmd, NULL), 0);
    snprintf(cmd, sizeof cmd, "%s -o %s2.exr --stats %s2.json", args, name, name);
    snprintf(a, sizeof a, "%s2.txt", name);
    assert_int_equal(mpi_run(2, cmd, a), 0);
    snprintf(a, sizeof a, "%s1.exr", name);
    snprintf(b, sizeof b, "%s2.exr", name);
    assert_same_pixels(a, b);
    if (ckpt) {
        snprintf(a, sizeof a, "%s1.exr.ckpt", name);
        snprintf(b, sizeof b, "%s2.exr.ckpt", name);
        assert_true(same_bytes(a, b));
    }
    snprintf(b, sizeof b, "%s2.json", name);
    assert_contains(b, "\"ranks\": 2,");
}

/* pt shares each pass by rows: 2 ranks give one process's pixels bit for bit. An odd height
 * gives the ranks different row counts. */
static void test_mpi_pt_two_ranks_are_one_process(void **state)
{
    (void)state;
    MPI_READY();
    render_one_and_two("render " SCENE " --mode pt --width 64 --height 61 --spp 13 --quiet", "pt", 0);
    assert_contains("pt2.json", "\"spp\": 13,");
    assert_true(gb_test_no_tmp_files());
}

/* gbgi shares the rounds: 2 ranks give one process's film with an explicit --round-spp (6
 * rounds in 3 steps) and with the default plan (a 1-spp pilot alone, then budget-sized rounds
 * of 4, 4, 4, 3 two at a time: the rounds after the pilot are sized by its measurement on
 * every rank count). */
static void test_mpi_gbgi_two_ranks_are_one_process(void **state)
{
    (void)state;
    MPI_READY();
    render_one_and_two("render " SCENE " --width 64 --height 64 --spp 24 --round-spp 4 --quiet", "g", 1);
    assert_contains("g2.json", "\"rounds\": 6,");
    render_one_and_two("render " SCENE " --width 48 --height 48 --spp 16 --mem-budget 8M --quiet", "d", 1);
    assert_contains("d1.json", "\"rounds\": 5,");
    assert_contains("d2.json", "\"rounds\": 5,");
    assert_true(gb_test_no_tmp_files());
}

/* Devices that hold rounds of at most 3 spp (the GBGI_OOM_ABOVE_SPP hook): the first 4-spp
 * round runs out of memory, and the plan shrinks to 2-spp rounds from it on, on every rank as
 * in one process: 9 rounds instead of 5, the one-process bytes, another image than without
 * the shrink. */
static void test_mpi_device_oom_shrinks_as_one_process(void **state)
{
    (void)state;
    MPI_READY();
    const char *plan = "render " SCENE " --width 48 --height 48 --spp 16 --mem-budget 8M --quiet";
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s -o free.exr", plan);
    assert_int_equal(run(cmd, NULL), 0);
    setenv("GBGI_OOM_ABOVE_SPP", "3", 1);
    render_one_and_two(plan, "o", 1);
    unsetenv("GBGI_OOM_ABOVE_SPP");
    assert_contains("o2.txt", "device out of memory at 4 spp per round; retrying with 2");
    assert_contains("o1.json", "\"rounds\": 9,");
    assert_contains("o2.json", "\"rounds\": 9,");
    assert_false(same_bytes("free.exr.ckpt", "o1.exr.ckpt"));
}

/* Starts "LAUNCHER -n 2 gbgi ARGS" in the background, waits until its first checkpoint is
 * written and a second more, then sends signal sig to the last-started rank (rank_kill) or to
 * the launcher, which forwards SIGTERM to every rank and kills them a second later (Open
 * MPI's mpirun). The ranks are the launcher's children, found in /proc/N/stat (the field
 * after the parenthesised name: state, then parent). Returns the job's exit code. */
static int mpi_run_and_signal(const char *args, const char *ckpt, const char *sig, int rank_kill)
{
    FILE *f = fopen(path_of("signal.sh"), "w");
    assert_non_null(f);
    fprintf(f, "cd '%s' || exit 1\n", gb_test_dir);
    fprintf(f, LAUNCH " -n 2 %s %s > sig.txt 2>&1 &\npid=$!\n", getenv("GBGI_MPIEXEC"), gb_test_binary(), args);
    fprintf(f, "for i in $(seq 600); do [ -f %s ] && break; sleep 0.1; done\nsleep 1\n", ckpt);
    if (rank_kill)
        fprintf(f, "target=$(awk -v p=$pid '{ sub(/.*\\) /, \"\"); if ($2 == p) { split(FILENAME, a, \"/\"); "
                   "print a[3] } }' /proc/[0-9]*/stat 2>/dev/null | sort -n | tail -n 1)\n");
    else
        fprintf(f, "target=$pid\n");
    fprintf(f, "kill -%s $target\nwait $pid\necho $? > sig.rc\n", sig);
    fclose(f);
    char sh[1024];
    snprintf(sh, sizeof sh, "timeout -k 10 300 sh %s", path_of("signal.sh"));
    assert_int_equal(system(sh), 0);
    char *rc = slurp("sig.rc");
    assert_non_null(rc);
    int code = atoi(rc);
    free(rc);
    return code;
}

/* A rank killed mid-render (SIGKILL after its round 3 is done, the GBGI_KILL_AT_ROUND hook):
 * the job ends without an image, and the checkpoint holds only the rounds every rank finished
 * (rounds 0 and 1 of 4 spp, the first step); --resume with one process, or with two ranks
 * after another such death, gives the uninterrupted bytes. Then real signals at a moment the
 * test does not choose: SIGKILL to one rank, SIGTERM to the launcher (a Ctrl-C to the job:
 * mpirun kills the ranks a second later), SIGUSR2 to the launcher (the graceful stop); the
 * checkpoint left loads and a render resumed from it to 8 spp more is the one-process render
 * of that many spp. */
static void test_mpi_killed_rank_resumes_to_the_same_bytes(void **state)
{
    (void)state;
    MPI_READY();
    const char *args = "render " SCENE " --width 64 --height 64 --spp 24 --round-spp 4 --seed 3 --quiet";
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s -o full.exr", args);
    assert_int_equal(run(cmd, NULL), 0);

    setenv("GBGI_KILL_AT_ROUND", "3", 1);
    snprintf(cmd, sizeof cmd, "%s -o k1.exr", args);
    assert_int_not_equal(mpi_run(2, cmd, "k1.txt"), 0);
    snprintf(cmd, sizeof cmd, "%s -o k2.exr", args);
    assert_int_not_equal(mpi_run(2, cmd, NULL), 0);
    unsetenv("GBGI_KILL_AT_ROUND");
    assert_false(exists("k1.exr"));
    assert_int_equal(checkpoint_spp("k1.exr.ckpt"), 8);
    snprintf(cmd, sizeof cmd, "%s -o k1.exr --resume", args);
    assert_int_equal(run(cmd, "r1.txt"), 0);
    assert_true(same_bytes("k1.exr.ckpt", "full.exr.ckpt"));
    assert_same_pixels("k1.exr", "full.exr");
    snprintf(cmd, sizeof cmd, "%s -o k2.exr --resume", args);
    assert_int_equal(mpi_run(2, cmd, NULL), 0);
    assert_true(same_bytes("k2.exr.ckpt", "full.exr.ckpt"));

    /* Real signals. The voxel scale is given, so that renders of other spp use the same. */
    static const struct {
        const char *sig;
        int rank, graceful;
    } cases[] = {{"KILL", 1, 0}, {"TERM", 0, 0}, {"USR2", 0, 1}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const char *base = "render " SCENE " --width 48 --height 48 --round-spp 4 --voxel-px 2 --seed 4 --quiet";
        unlink(path_of("s.exr.ckpt"));
        unlink(path_of("s.exr"));
        snprintf(cmd, sizeof cmd, "%s --spp 4000 -o s.exr", base);
        int code = mpi_run_and_signal(cmd, "s.exr.ckpt", cases[c].sig, cases[c].rank);
        uint64_t spp = checkpoint_spp("s.exr.ckpt");
        printf("SIG%s to %s: exit %d, checkpoint at %llu spp\n", cases[c].sig, cases[c].rank ? "a rank" : "mpiexec",
               code, (unsigned long long)spp);
        assert_true(spp >= 8 && spp < 4000 && spp % 8 == 0); /* whole steps of two 4-spp rounds */
        if (cases[c].graceful) {
            /* mpirun forwards SIGUSR2 to every rank: they finish the step, and rank 0 writes
             * the image of what the checkpoint holds and exits 3 (interrupted). */
            assert_int_equal(code, 3);
            gb_exr_attr_value v;
            assert_int_equal(gb_exr_read_attr(path_of("s.exr"), "gbgi:spp", &v), GB_OK);
            assert_int_equal((uint64_t)v.i, spp);
        } else {
            assert_int_not_equal(code, 0);
        }
        snprintf(cmd, sizeof cmd, "%s --spp %llu -o s.exr --resume", base, (unsigned long long)spp + 8);
        assert_int_equal(mpi_run(2, cmd, NULL), 0);
        snprintf(cmd, sizeof cmd, "%s --spp %llu -o s1.exr", base, (unsigned long long)spp + 8);
        assert_int_equal(run(cmd, NULL), 0);
        assert_true(same_bytes("s.exr.ckpt", "s1.exr.ckpt"));
    }
}

/* `gbgi devices` under the launcher: rank 0 lists the devices once, then a line per rank with
 * its node, local rank and device. */
static void test_mpi_devices_lists_each_rank(void **state)
{
    (void)state;
    MPI_READY();
    assert_int_equal(mpi_run(2, "devices", "dev.txt"), 0);
    assert_contains("dev.txt", "# 2 MPI ranks");
    assert_contains("dev.txt", "rank 0 ");
    assert_contains("dev.txt", "rank 1 ");
    assert_contains("dev.txt", "local 1/2");
    assert_lacks("dev.txt", "no device (");
}

static int setup(void **state)
{
    /* Open MPI refuses to start as root without these; CI runs as root. */
    if (geteuid() == 0) {
        setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
        setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
    }
    return gb_test_dir_setup(state);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mpi_pt_two_ranks_are_one_process),
        cmocka_unit_test(test_mpi_gbgi_two_ranks_are_one_process),
        cmocka_unit_test(test_mpi_device_oom_shrinks_as_one_process),
        cmocka_unit_test(test_mpi_killed_rank_resumes_to_the_same_bytes),
        cmocka_unit_test(test_mpi_devices_lists_each_rank),
    };
    return cmocka_run_group_tests(tests, setup, gb_test_dir_teardown);
}
