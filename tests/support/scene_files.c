/* SPDX-License-Identifier: MIT */
#include "support/scene_files.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"

const char *gb_test_source_dir(void)
{
    const char *s = getenv("GBGI_SOURCE_DIR");
    return s && *s ? s : GB_SOURCE_DIR;
}

void gb_test_scene_path(char *out, size_t size, const char *sub, const char *file)
{
    snprintf(out, size, "%s/scenes/%s/%s", gb_test_source_dir(), sub, file);
}

gb_status gb_test_load_logged(const char *path, const gb_scene_opts *opts, gb_scene **out, char *log,
                              size_t size)
{
    memset(log, 0, size);
    FILE *stream = fmemopen(log, size - 1, "w");
    if (!stream)
        return gb_errorf(GB_IO, "%s: cannot capture the log", path);
    gb_log_set_stream(stream);
    gb_log_clear_last_error();
    gb_status st = gb_scene_load(path, opts, out);
    fflush(stream);
    gb_log_set_stream(NULL);
    fclose(stream);
    return st;
}
