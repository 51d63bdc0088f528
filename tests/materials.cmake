# SPDX-License-Identifier: MIT
# alphaMode, KHR_texture_transform, TEXCOORD_1, COLOR_0 and KHR_materials_clearcoat (issue 22):
# the loader and renders against closed forms. test_materials renders gbgi with its graph stages
# on the host reference (label cpu), test_materials_cl on the OpenCL device (label opencl).
gb_add_test(materials SOURCES test_materials.c LABELS cpu TIMEOUT 600)
gb_add_test(materials_cl SOURCES test_materials.c LABELS opencl TIMEOUT 600)
target_compile_definitions(test_materials_cl PRIVATE GB_TEST_DEVICE=1)
