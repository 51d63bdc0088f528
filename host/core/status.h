/* SPDX-License-Identifier: MIT */
#ifndef GB_CORE_STATUS_H
#define GB_CORE_STATUS_H

/* One list of result codes for the whole host (libuv's UV_ERRNO_MAP). Every fallible function
 * returns a gb_status; GB_OK is 0. The message of the fault is logged where it is found
 * (gb_errorf), callers only pass the code up. */
#define GB_STATUS_MAP(X)                                                     \
    X(OK, "ok")                                                              \
    X(NOMEM, "out of host memory")                                           \
    X(IO, "input/output error")                                              \
    X(USAGE, "invalid argument")                                             \
    X(GLTF, "invalid or unsupported glTF scene")                             \
    X(UNSUPPORTED, "unsupported feature")                                    \
    X(EMBREE, "Embree error")                                                \
    X(EXR, "OpenEXR error")                                                  \
    X(NO_PLATFORM, "no OpenCL platform")                                     \
    X(NO_DEVICE, "no OpenCL device")                                         \
    X(MISSING_EXTENSION, "OpenCL device lacks a needed extension")           \
    X(KERNEL_BUILD, "OpenCL kernel build failed")                            \
    X(OPENCL, "OpenCL error")                                                \
    X(DEVICE_OOM, "out of device memory")                                    \
    X(TABLE_FULL, "hash table full")                                         \
    X(RANGE, "value outside the supported range")                            \
    X(INTERRUPTED, "interrupted")                                            \
    X(PEER, "another MPI rank failed")

typedef enum gb_status {
#define GB_STATUS_ENUM(name, msg) GB_##name,
    GB_STATUS_MAP(GB_STATUS_ENUM)
#undef GB_STATUS_ENUM
    GB_STATUS_COUNT
} gb_status;

/* Returns the code's name without prefix ("DEVICE_OOM"); static storage. */
const char *gb_status_name(gb_status st);

/* Returns a short static description of the code. */
const char *gb_status_message(gb_status st);

#endif
