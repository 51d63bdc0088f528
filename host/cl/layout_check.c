/* SPDX-License-Identifier: MIT */
/* C11 checks of the structs shared with kernels (STYLE B2); the device side is checked by
 * tests/test_layout.c through kernels/test/layout_probe.cl. */
#include <stddef.h>

#include "common/bsdf.h"
#include "common/layout.h"
#include "common/material.h"
#include "gbgi/params.h"

_Static_assert(sizeof(gb_graph_params) == 16, "gb_graph_params is one 16-byte row");
_Static_assert(offsetof(gb_graph_params, num_channels) == 12, "gb_graph_params layout");
_Static_assert(sizeof(gb_csr_params) == 32, "gb_csr_params is two 16-byte rows");
_Static_assert(offsetof(gb_csr_params, chunk) == 16, "gb_csr_params row 1 starts at 16");
_Static_assert(sizeof(gb_gbgi_params) == 96, "gb_gbgi_params is six 16-byte rows");
_Static_assert(offsetof(gb_gbgi_params, num_records) == 32, "gb_gbgi_params row 2 starts at 32");
_Static_assert(offsetof(gb_gbgi_params, flags) == 80, "gb_gbgi_params row 5 starts at 80");
_Static_assert(sizeof(gb_material) == 112, "gb_material is seven 16-byte rows");
_Static_assert(offsetof(gb_material, transmission) == 48, "gb_material row 3 starts at 48");
_Static_assert(offsetof(gb_material, base_alpha) == 80, "gb_material row 5 starts at 80");
_Static_assert(offsetof(gb_material, clearcoat_roughness) == 96, "gb_material row 6 starts at 96");
_Static_assert(sizeof(gb_bsdf) == 64, "gb_bsdf is uploaded as is: 16 scalars, no implicit padding");

/* A translation unit must declare something under -Wpedantic. */
typedef int gb_layout_check_unit;
