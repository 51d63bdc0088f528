/* SPDX-License-Identifier: MIT */
/* Fault injection (issue 6): the k-th allocation (host or device, one counter) fails, for every
 * k up to the number of allocations of a small gbgi render. Each run must end cleanly: GB_OK
 * (when a device allocation failed inside a round of more than 1 spp, the round is halved and
 * retried, DESIGN §7) or a clean GB_NOMEM / GB_DEVICE_OOM, never a crash, and no leak (the asan
 * preset runs this file with LeakSanitizer). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "graph/gbgi.h"
#include "image/film.h"
#include "scene/scene.h"
#include "support/cl_fixture.h"
#include "trace/render.h"
#include "trace/tracer.h"

typedef struct run_result {
    gb_status st;
    uint32_t spp;
    long allocations;
} run_result;

/* One small render: scene, tracer, film and two gbgi rounds (1 + 2 spp) on the device. */
static run_result render_once(long fail_at)
{
    run_result r = {GB_OK, 0, 0};
    long before = gb_fault_count();
    gb_fault_set(fail_at);
    gb_scene *s = NULL;
    gb_tracer *tr = NULL;
    gb_film film = {0};
    r.st = gb_scene_cornell(&s);
    if (!r.st)
        r.st = gb_tracer_create(s, &tr);
    if (!r.st)
        r.st = gb_film_init(&film, 6, 5);
    if (!r.st) {
        gb_render_opts o;
        memset(&o, 0, sizeof o);
        o.width = 6;
        o.height = 5;
        o.spp = 3;
        o.max_depth = 8;
        o.threads = 1;
        o.quiet = 1;
        gb_gbgi_opts g;
        gb_gbgi_opts_default(&g);
        g.mem_budget = 90000; /* a 1-spp pilot, then a 2-spp round that a device OOM can halve */
        gb_render_stats rs = {0};
        gb_gbgi_stats gs;
        r.st = gb_gbgi_render(tr, &o, &g, &film, &rs, &gs);
        r.spp = rs.spp;
    }
    gb_film_cleanup(&film);
    gb_tracer_destroy(tr);
    gb_scene_free(s);
    gb_fault_set(0);
    r.allocations = gb_fault_count() - before;
    return r;
}

static void test_faults_every_allocation_ends_cleanly(void **state)
{
    gb_cl_context *ctx;
    GB_CL_FIXTURE(state, ctx);
    /* On Oclgrind, where a render of this test takes about 1.5 s, every 7th allocation fails
     * in turn (the host's handling of each is checked on PoCL, with LeakSanitizer in asan). */
    const long stride = gb_cl_fixture_simulated(ctx) ? 7 : 1;
    run_result clean = render_once(0);
    assert_int_equal(clean.st, GB_OK);
    assert_int_equal(clean.spp, 3);
    long n = clean.allocations;
    printf("a clean render makes %ld allocations\n", n);
    assert_true(n > 20);
    int ok = 0, nomem = 0, oom = 0;
    if (stride > 1)
        printf("on Oclgrind: failing one in %ld of them\n", stride);
    for (long k = 1; k <= n; k += stride) {
        run_result r = render_once(k);
        if (r.st == GB_OK) {
            /* The failure fell on an allocation the render can do without (a device OOM that
             * halved a round, or a cache it skips): the image is still complete. */
            assert_int_equal(r.spp, 3);
            ok++;
        } else if (r.st == GB_NOMEM) {
            nomem++;
        } else if (r.st == GB_DEVICE_OOM) {
            oom++;
        } else {
            fail_msg("allocation %ld of %ld: unexpected status %s (%s)", k, n, gb_status_name(r.st),
                     gb_log_last_error());
        }
    }
    printf("failing %ld allocations in turn: %d completed (round halved or cache skipped), %d NOMEM, %d "
           "DEVICE_OOM\n",
           (n + stride - 1) / stride, ok, nomem, oom);
    assert_true(nomem > 0);
    assert_true(oom > 0);
    assert_true(ok > 0); /* some device OOM inside a 2-spp round was absorbed by halving it */
}

int main(void)
{
    gb_log_set_level(GB_LOG_ERROR + 0);
    FILE *devnull = fopen("/dev/null", "w");
    if (devnull)
        gb_log_set_stream(devnull);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_faults_every_allocation_ends_cleanly),
    };
    int rc = cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
    if (devnull)
        fclose(devnull);
    return rc;
}
