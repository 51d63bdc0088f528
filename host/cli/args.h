/* SPDX-License-Identifier: MIT */
#ifndef GB_CLI_ARGS_H
#define GB_CLI_ARGS_H

#include <stdint.h>
#include <stddef.h>
#include <stdio.h>

/* Option-value parsers shared by the sub-commands. Each returns 1 and writes *out when s is a
 * whole, valid value, else 0 (the caller reports a usage error naming the option). */

/* A decimal integer in [lo, hi]. */
int gb_parse_long(const char *s, long lo, long hi, long *out);

/* A positive byte count, with an optional K, M or G suffix (powers of 1024). */
int gb_parse_bytes(const char *s, uint64_t *out);

struct gb_gbgi_opts;

/* Applies one gbgi option (its long name without dashes: voxel-px, gather, near-specular,
 * round-spp, mem-budget, progressive, resume, device, graph-host, exact-gather) to g. Returns 1
 * when applied, 0 when name is not a gbgi option, -1 when the value is invalid (msg then says
 * why, naming the option). */
int gb_parse_gbgi_option(const char *name, const char *value, struct gb_gbgi_opts *g, char *msg, size_t msg_size);

struct gb_env_settings;

/* Applies one environment option (env, env-color, env-strength, env-rotate: its long name
 * without dashes) to e, marking it set. Returns 1 when applied, 0 when the value is invalid
 * (msg then says why, naming the option). */
int gb_parse_env_option(const char *name, const char *value, struct gb_env_settings *e, char *msg, size_t msg_size);

/* Prints "CMD: <fmt with arg>" and the usage text to stderr; returns GB_USAGE (exit code 2). */
int gb_usage_error(const char *cmd, const char *usage, const char *fmt, const char *arg);

/* Writes s as a JSON string literal (quotes, backslashes and control characters escaped). */
void gb_json_string(FILE *f, const char *s);

#endif
