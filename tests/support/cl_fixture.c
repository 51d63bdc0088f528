/* SPDX-License-Identifier: MIT */
#include "support/cl_fixture.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"

int gb_cl_fixture_setup(void **state)
{
    *state = NULL;
    setenv("GBGI_CL_WERROR", "1", 0);
    const char *req = getenv("GBGI_REQUIRE_DEVICE");
    int required = req && strcmp(req, "1") == 0;
    gb_cl_context *ctx = NULL;
    gb_status st = gb_cl_context_create(NULL, &ctx);
    if (st != GB_OK) {
        fprintf(stderr, "%s: no usable OpenCL device (%s)\n", required ? "FAIL" : "skip", gb_status_name(st));
        return required ? -1 : 0;
    }
    gb_cl_fixture *f = gb_calloc(1, sizeof *f);
    if (!f) {
        gb_cl_context_destroy(ctx);
        return -1;
    }
    f->ctx = ctx;
    *state = f;
    return 0;
}

int gb_cl_fixture_teardown(void **state)
{
    gb_cl_fixture *f = *state;
    if (f) {
        gb_cl_context_destroy(f->ctx);
        gb_free(f);
    }
    *state = NULL;
    return 0;
}

int gb_cl_fixture_simulated(const gb_cl_context *ctx)
{
    return ctx && strcmp(ctx->info.platform, "Oclgrind") == 0;
}
