/* SPDX-License-Identifier: MIT */
#include "core/signal.h"

#include <signal.h>
#include <string.h>
#include <unistd.h>

static volatile sig_atomic_t g_flag;

static void on_signal(int sig)
{
    if (g_flag) {
        signal(sig, SIG_DFL);
        return;
    }
    g_flag = 1;
    static const char msg[] = "\ngbgi: interrupted: finishing the current pass or round, then writing what is done\n";
    ssize_t r = write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)r;
}

void gb_interrupt_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    /* Open MPI's mpirun forwards SIGUSR2 to every rank (4.1.4 here: not SIGUSR1, which its
     * documentation lists too), while SIGINT and SIGTERM to it kill the ranks a second after
     * it forwards SIGTERM: SIGUSR2 is how a job under mpirun stops after its current round
     * with the image written. */
    sigaction(SIGUSR2, &sa, NULL);
}

int gb_interrupted(void) { return g_flag != 0; }

void gb_interrupt_request(int on) { g_flag = on ? 1 : 0; }
