/* SPDX-License-Identifier: MIT */
#ifndef GB_CORE_LOG_H
#define GB_CORE_LOG_H

#include <stdio.h>

#include "core/status.h"

typedef enum gb_log_level {
    GB_LOG_ERROR = 0,
    GB_LOG_WARN = 1,
    GB_LOG_INFO = 2,
    GB_LOG_DEBUG = 3
} gb_log_level;

/* Messages at or below this level are printed (default GB_LOG_INFO; --quiet sets GB_LOG_WARN). */
void gb_log_set_level(gb_log_level level);
gb_log_level gb_log_get_level(void);

/* Redirects log output (default stderr). Tests point it at a memory buffer to check messages. */
void gb_log_set_stream(FILE *stream);

/* Starts every line with prefix (at most 31 bytes; "" or NULL: none), e.g. "rank 3: " for the
 * MPI ranks other than 0. */
void gb_log_set_prefix(const char *prefix);

/* Keeps a copy of the last error message (any level ERROR) for tests: returns "" when none. */
const char *gb_log_last_error(void);
void gb_log_clear_last_error(void);

void gb_logf(gb_log_level level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Logs "error: <message>" and returns st, so that a fault is reported where it is found:
 *   return gb_errorf(GB_GLTF, "%s: accessor %d: index %u >= %u vertices", path, a, i, n); */
gb_status gb_errorf(gb_status st, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#define gb_warnf(...) gb_logf(GB_LOG_WARN, __VA_ARGS__)
#define gb_infof(...) gb_logf(GB_LOG_INFO, __VA_ARGS__)
#define gb_debugf(...) gb_logf(GB_LOG_DEBUG, __VA_ARGS__)

#endif
