/* SPDX-License-Identifier: MIT */
#include "core/progress.h"

#include <pthread.h>
#include <stdio.h>
#include <time.h>
#include <unistd.h>

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;

double gb_time_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void gb_progress_init(gb_progress *p, const char *label, int quiet)
{
    p->label = label;
    p->phase = NULL;
    p->start = gb_time_now();
    p->rate_start = p->start;
    p->rate_done = 0.0;
    p->last = 0.0;
    p->quiet = quiet;
    p->tty = isatty(STDERR_FILENO);
    p->printed = 0;
}

/* Draws the line; the caller holds g_lock. */
static void draw(gb_progress *p, double now, double done, double total, uint64_t rays, int round, int rounds)
{
    p->last = now;
    double el = now - p->start;
    char rbuf[32] = "", tail[160];
    if (round > 0 && rounds > 0)
        snprintf(rbuf, sizeof rbuf, "  round %d/%d", round, rounds);
    else if (round > 0)
        snprintf(rbuf, sizeof rbuf, "  round %d", round);
    if (p->phase) {
        snprintf(tail, sizeof tail, "%s", p->phase);
    } else if (done > p->rate_done && total > done) {
        double eta = (now - p->rate_start) * (total - done) / (done - p->rate_done);
        snprintf(tail, sizeof tail, "ETA %.1f s", eta);
    } else {
        snprintf(tail, sizeof tail, "%s", total > done ? "ETA after the next round" : "ETA 0.0 s");
    }
    fprintf(stderr, "%s[%s]%s  spp %.1f/%.0f  %.2f Mrays/s  %.1f s  %s%s", p->tty ? "\r" : "", p->label, rbuf, done,
            total, el > 0.0 ? 1e-6 * (double)rays / el : 0.0, el, tail, p->tty ? "   " : "\n");
    fflush(stderr);
    p->printed = 1;
}

void gb_progress_update(gb_progress *p, double done, double total, uint64_t rays, int round, int rounds)
{
    if (p->quiet)
        return;
    double now = gb_time_now();
    double interval = p->tty ? 0.25 : 5.0;
    if (now - p->last < interval)
        return;
    pthread_mutex_lock(&g_lock);
    if (now - p->last >= interval)
        draw(p, now, done, total, rays, round, rounds);
    pthread_mutex_unlock(&g_lock);
}

void gb_progress_phase(gb_progress *p, const char *phase)
{
    pthread_mutex_lock(&g_lock);
    p->phase = phase;
    if (!p->quiet && phase) {
        double now = gb_time_now();
        fprintf(stderr, "%s[%s]  %.1f s  %s%s", p->tty ? "\r" : "", p->label, now - p->start, phase,
                p->tty ? "                              " : "\n");
        fflush(stderr);
        p->printed = 1;
    }
    pthread_mutex_unlock(&g_lock);
}

void gb_progress_rebase(gb_progress *p, double done)
{
    pthread_mutex_lock(&g_lock);
    p->rate_start = gb_time_now();
    p->rate_done = done;
    pthread_mutex_unlock(&g_lock);
}

void gb_progress_finish(gb_progress *p)
{
    if (!p->quiet && p->printed && p->tty)
        fputc('\n', stderr);
}
