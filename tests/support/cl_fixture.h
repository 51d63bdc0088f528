/* SPDX-License-Identifier: MIT */
#ifndef GB_TESTS_CL_FIXTURE_H
#define GB_TESTS_CL_FIXTURE_H

/* One OpenCL context per test file (PoCL builds programs slowly), STYLE B5. Use as cmocka's group
 * setup/teardown:
 *   cmocka_run_group_tests(tests, gb_cl_fixture_setup, gb_cl_fixture_teardown);
 * and begin each test with GB_CL_FIXTURE(state, ctx). Without a device the setup still succeeds
 * with a NULL state and every test is skipped with a message, unless GBGI_REQUIRE_DEVICE=1, when
 * the setup fails (cmocka then runs no test and the binary fails). The setup also sets
 * GBGI_CL_WERROR=1, so that every kernel the tests build is built with -Werror. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "cl/device.h"

typedef struct gb_cl_fixture {
    gb_cl_context *ctx;
} gb_cl_fixture;

int gb_cl_fixture_setup(void **state);
int gb_cl_fixture_teardown(void **state);

/* Nonzero when ctx is Oclgrind's simulated device (its platform "Oclgrind"), under which
 * tools/oclgrind-check.sh runs the opencl tests with its data-race and uninitialised-value checks.
 * It runs kernels 100-1000x slower than PoCL, so the tests choose smaller sizes there that still
 * reach the code paths they test, with every assertion kept; on every other device they run
 * as they are. */
int gb_cl_fixture_simulated(const gb_cl_context *ctx);

#define GB_CL_FIXTURE(state, ctx_var)                                                  \
    do {                                                                               \
        if (*(state) == NULL) {                                                        \
            print_message("skipped: no usable OpenCL device (see gbgi devices)\n");   \
            skip();                                                                    \
        }                                                                              \
        (ctx_var) = ((gb_cl_fixture *)*(state))->ctx;                                  \
    } while (0)

/* For a test file built twice, once on the host reference and once with GB_TEST_DEVICE on the
 * device (test_gbgi.c, test_materials.c): in the device build the test needs the fixture's
 * device (GB_CL_FIXTURE), in the host build it runs as it is. */
#ifdef GB_TEST_DEVICE
#define GB_CL_NEED_DEVICE(state)                                               \
    do {                                                                       \
        gb_cl_context *ctx_;                                                   \
        GB_CL_FIXTURE(state, ctx_);                                            \
        (void)ctx_;                                                            \
    } while (0)
/* Nonzero when the fixture's device is Oclgrind's (gb_cl_fixture_simulated). */
static inline int gb_cl_state_simulated(void **state)
{
    return *state && gb_cl_fixture_simulated(((const gb_cl_fixture *)*state)->ctx);
}
#else
#define GB_CL_NEED_DEVICE(state) (void)(state)
static inline int gb_cl_state_simulated(void **state)
{
    (void)state;
    return 0;
}
#endif

/* A statistical test (means, errors against references, at the sizes and spp its thresholds
 * were set for): skipped on Oclgrind, saying why, since at those sizes it would take hours
 * there and smaller ones would void its thresholds. The kernels it launches are checked there
 * by the exact tests (test_gbgi_device_matches_host compares every gbgi kernel with the host
 * reference). */
#define GB_CL_NEED_DEVICE_STATISTICAL(state)                                                                  \
    do {                                                                                                      \
        GB_CL_NEED_DEVICE(state);                                                                             \
        if (gb_cl_state_simulated(state)) {                                                                   \
            print_message("skipped on Oclgrind: statistical, its thresholds need its sizes and spp, hours "  \
                          "there; its kernels are checked by the exact tests\n");                            \
            skip();                                                                                           \
        }                                                                                                     \
    } while (0)

#endif
