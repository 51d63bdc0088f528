/* SPDX-License-Identifier: MIT */
#ifndef GB_CORE_SIGNAL_H
#define GB_CORE_SIGNAL_H

/* SIGINT / SIGTERM (and SIGUSR2, which mpirun forwards to every rank) handling for long
 * renders: the first signal sets a flag that the render loops poll between passes and rounds
 * (they finish or abandon the current one, keep what is done, and return GB_INTERRUPTED, so
 * that the image so far and the checkpoint are written); a second signal restores the
 * default action, so that a third ends the process at once. */
void gb_interrupt_install(void);

/* 1 once SIGINT, SIGTERM or SIGUSR2 arrived (or gb_interrupt_request() was called). */
int gb_interrupted(void);

/* Sets or clears the flag by hand (tests). */
void gb_interrupt_request(int on);

#endif
