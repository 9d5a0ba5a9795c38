/*
 * pid.c: a position PID controller in C over libstampd_client (stampd.h).
 *
 * Usage: pid PREFIX ROOT CYCLES STEP
 *   PREFIX  the daemon's service prefix ("-" for the default)
 *   ROOT    the daemon's iceoryx2 root ("-" for iceoryx2's default)
 *   CYCLES  how many estimates to answer
 *   STEP    the step, counts, relative to the starting position
 *
 * Build: cc -I shm-schema/include pid.c target/release/libstampd_client.a -lpthread -ldl -lm
 * It prints the mean and largest tracking error of the last quarter of the run.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stampd.h"

#define KP 0.01     /* V per count */
#define KI 0.07     /* V per count and second */
#define KD 0.0004   /* V per count/s */
#define LIMIT 5.0   /* V */
#define CLOCK_HZ 20e6

static double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s PREFIX ROOT CYCLES STEP\n", argv[0]);
        return 2;
    }
    const char *prefix = strcmp(argv[1], "-") == 0 ? NULL : argv[1];
    const char *root = strcmp(argv[2], "-") == 0 ? NULL : argv[2];
    long cycles = atol(argv[3]);
    double step = atof(argv[4]);
    if (cycles <= 0) {
        fprintf(stderr, "CYCLES: %s is not a positive number\n", argv[3]);
        return 2;
    }

    stampd_client_t *client = NULL;
    stampd_status_t st = stampd_open(prefix, root, 1, &client);
    if (st != STAMPD_OK) {
        fprintf(stderr, "stampd_open: %s\n", stampd_status_str(st));
        return 1;
    }

    stampd_estimate_sample_t s;
    double integral = 0.0, target = 0.0, sum_err = 0.0, max_err = 0.0;
    uint64_t prev_ticks = 0;
    long tail = 0, timeouts = 0, late = 0;
    for (long k = 0; k < cycles; k++) {
        st = stampd_wait(client, 1000000000ull, STAMPD_WAIT_EVENT, &s);
        if (st == STAMPD_TIMEOUT && ++timeouts < 10) {
            k--; /* a slow daemon: wait again, at most 10 s in all */
            continue;
        }
        if (st != STAMPD_OK) {
            fprintf(stderr, "stampd_wait: %s\n", stampd_status_str(st));
            stampd_close(client);
            return 1;
        }
        if (k == 0) {
            target = s.position + step;
            prev_ticks = s.freeze_ticks;
        }
        double dt = (double)(s.freeze_ticks - prev_ticks) / CLOCK_HZ;
        prev_ticks = s.freeze_ticks;
        double e = target - s.position;
        double candidate = clamp(integral + KI * e * dt, -LIMIT, LIMIT);
        double u = KP * e + candidate - KD * s.velocity;
        double out = clamp(u, -LIMIT, LIMIT);
        if (out == u || (e > 0) != (u > 0)) {
            integral = candidate; /* anti-windup: no integration into the limit */
        }
        /* wait, then answer: with the daemon's same-cycle command on, an answer before the
         * estimate's command deadline reaches the DAC in the same cycle */
        st = stampd_answer(client, &s, out);
        if (st == STAMPD_LATE) {
            late++;
        } else if (st != STAMPD_OK) {
            fprintf(stderr, "stampd_answer: %s\n", stampd_status_str(st));
            stampd_close(client);
            return 1;
        }
        if (k >= cycles - cycles / 4) {
            sum_err += e;
            max_err = fmax(max_err, fabs(e));
            tail++;
        }
    }
    stampd_send_command(client, s.cycle, 0.0, STAMPD_COMMAND_ZERO);

    stampd_stats_t stats;
    st = stampd_stats(client, &stats);
    if (st == STAMPD_OK) {
        printf("daemon: %.1f Hz, %llu cycles\n", stats.rate_hz, (unsigned long long)stats.cycles);
    }
    printf("mean_error=%.6f max_error=%.6f cycles=%ld late=%ld\n", tail ? sum_err / tail : 0.0,
           max_err, cycles, late);
    stampd_close(client);
    return 0;
}
