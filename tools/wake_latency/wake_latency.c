/* How long a thread asleep on a condition variable takes to run once signalled, after the
 * signalling thread has paused PAUSE_MS with the waiter idle (docs/ARCHITECTURE.md section
 * 11, "Threads": why `tmu bench` times the fast path after one untimed call). The signaller
 * spins after each signal, as a thread that goes on working does, until the waiter has run
 * or 10 ms have passed.
 *
 *   cc -O2 -o /tmp/wake_latency tools/wake_latency/wake_latency.c -lpthread
 *   /tmp/wake_latency PAUSE_MS [TRIALS]
 *
 * Prints the median and largest latency in microseconds and how many trials waited over
 * 1 ms (a trial that timed out counts as 10 ms). A benchmark, not a test: no figure is
 * checked. */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

static pthread_mutex_t m = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t c = PTHREAD_COND_INITIALIZER;
static int flag;
static _Atomic double woke;

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static void *waiter(void *arg) {
    (void)arg;
    for (;;) {
        pthread_mutex_lock(&m);
        while (!flag) pthread_cond_wait(&c, &m);
        flag = 0;
        pthread_mutex_unlock(&m);
        atomic_store(&woke, now());
    }
    return NULL;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc < 2 || atoi(argv[1]) < 0) {
        fprintf(stderr, "usage: %s PAUSE_MS [TRIALS]\n", argv[0]);
        return 2;
    }
    int pause = atoi(argv[1]);
    int trials = argc > 2 ? atoi(argv[2]) : 50;
    if (trials < 1 || trials > 100000) {
        fprintf(stderr, "%s: TRIALS must be 1..100000\n", argv[0]);
        return 2;
    }
    double *lat = malloc(sizeof *lat * trials);
    if (!lat) return 1;
    pthread_t t;
    if (pthread_create(&t, NULL, waiter, NULL) != 0) {
        fprintf(stderr, "%s: cannot start a thread\n", argv[0]);
        return 1;
    }
    int over = 0;
    for (int i = 0; i < trials; i++) {
        usleep(pause * 1000);
        atomic_store(&woke, 0.0);
        pthread_mutex_lock(&m);
        flag = 1;
        double sent = now();
        pthread_cond_signal(&c);
        pthread_mutex_unlock(&m);
        double w;
        while ((w = atomic_load(&woke)) == 0.0 && now() - sent < 0.010) {
        }
        lat[i] = (w == 0.0 ? 0.010 : w - sent) * 1e6;
        over += lat[i] > 1000.0;
    }
    qsort(lat, trials, sizeof *lat, cmp);
    printf("pause %d ms, %d trials: median %.1f us, largest %.1f us, %d over 1 ms\n", pause, trials,
           lat[trials / 2], lat[trials - 1], over);
    return 0;
}
