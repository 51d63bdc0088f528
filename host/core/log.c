/* SPDX-License-Identifier: MIT */
#include "core/log.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <pthread.h>

static gb_log_level g_level = GB_LOG_INFO;
static FILE *g_stream;
static char g_last_error[1024];
static char g_prefix[32];
static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;

void gb_log_set_level(gb_log_level level) { g_level = level; }
gb_log_level gb_log_get_level(void) { return g_level; }
void gb_log_set_stream(FILE *stream) { g_stream = stream; }
const char *gb_log_last_error(void) { return g_last_error; }
void gb_log_clear_last_error(void) { g_last_error[0] = '\0'; }
void gb_log_set_prefix(const char *prefix) { snprintf(g_prefix, sizeof g_prefix, "%s", prefix ? prefix : ""); }

static void vlog(gb_log_level level, const char *fmt, va_list ap)
{
    static const char *const prefix[] = {"error: ", "warning: ", "", ""};
    char msg[sizeof g_last_error];
    vsnprintf(msg, sizeof msg, fmt, ap);
    pthread_mutex_lock(&g_lock);
    if (level == GB_LOG_ERROR)
        memcpy(g_last_error, msg, sizeof msg);
    if (level <= g_level) {
        FILE *out = g_stream ? g_stream : stderr;
        fprintf(out, "%s%s%s\n", g_prefix, prefix[level], msg);
        fflush(out);
    }
    pthread_mutex_unlock(&g_lock);
}

void gb_logf(gb_log_level level, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(level, fmt, ap);
    va_end(ap);
}

gb_status gb_errorf(gb_status st, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(GB_LOG_ERROR, fmt, ap);
    va_end(ap);
    return st;
}
