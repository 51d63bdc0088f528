/* SPDX-License-Identifier: MIT */
#ifndef GB_TESTS_SCENE_FILES_H
#define GB_TESTS_SCENE_FILES_H

#include <stddef.h>

#include "core/status.h"
#include "scene/scene.h"

/* The committed scene files tests load: scenes/<sub>/<file> below the source tree, which is
 * GBGI_SOURCE_DIR (set by tests/CMakeLists.txt), else the tree the tests were built from. */
const char *gb_test_source_dir(void);
void gb_test_scene_path(char *out, size_t size, const char *sub, const char *file);

/* gb_scene_load(path, opts, out) with the log captured into log (size bytes, NUL-terminated
 * text of every line logged), so that a test can check the warnings a file gives. */
gb_status gb_test_load_logged(const char *path, const gb_scene_opts *opts, gb_scene **out, char *log,
                              size_t size);

#endif
