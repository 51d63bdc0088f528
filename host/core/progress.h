/* SPDX-License-Identifier: MIT */
#ifndef GB_CORE_PROGRESS_H
#define GB_CORE_PROGRESS_H

#include <stdint.h>

/* Monotonic wall clock in seconds. */
double gb_time_now(void);

/* A progress line on stderr ("[pt] round 2/4  spp 12/64  10.6 Mrays/s  ETA 3.1 s"), redrawn at
 * most every 0.25 s; silent when quiet or when stderr is not a terminal-like stream it can
 * rewrite (then it prints a plain line at most every 5 s). Thread-safe. */
typedef struct gb_progress {
    const char *label;
    const char *phase;       /* what is happening instead of progress (gb_progress_phase), or NULL */
    double start, last;
    double rate_start;       /* the ETA's rate counts from here (gb_progress_rebase) */
    double rate_done;        /* ... and from this many samples per pixel done */
    int quiet;
    int tty;
    int printed;
} gb_progress;

void gb_progress_init(gb_progress *p, const char *label, int quiet);

/* done/total in samples per pixel (fractional while a pass runs), rays so far, and an optional
 * round counter (round 0 = none). */
void gb_progress_update(gb_progress *p, double done, double total, uint64_t rays, int round, int rounds);

/* Shows `phase` ("building the device programs") at once, in place of the next updates' ETA,
 * until it is called with NULL. For work whose length the line cannot estimate. */
void gb_progress_phase(gb_progress *p, const char *phase);

/* Measures the ETA's rate from now and done on: the time so far (start-up, kernel compiles of
 * a first round) does not predict the rest. Until more is done, the line shows no ETA. */
void gb_progress_rebase(gb_progress *p, double done);

/* Ends the line. */
void gb_progress_finish(gb_progress *p);

#endif
