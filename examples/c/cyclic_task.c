/* A cyclic PLC/DCS task in plain C99 around libfhgpc, against a simulated
 * plant: what one task cycle does, and what the start-up, the retain memory,
 * a warm restart and an online retune look like.
 *
 *   cc -std=c99 -pedantic cyclic_task.c $(pkg-config --cflags --libs fhgpc) -lm
 *
 * The program checks its own run and exits non-zero if a check fails: the
 * loop starts in MANUAL and goes to AUTO without a bump; a stretch of BAD
 * measurements holds the output; the loop settles on each set point; a
 * controller restored from the retain buffer continues bit for bit like the
 * one that kept running; after a retune the input moves by at most the new
 * du_max per sample. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fhgpc.h"

/* The task's timing and the events of this run, in samples. */
#define N_SAMPLES 3000
#define MANUAL_UNTIL 100   /* the operator hands over to AUTO here */
#define BAD_FROM 700       /* a transmitter fault ... */
#define BAD_UNTIL 710      /* ... of ten samples */
#define RETAIN_EVERY 100   /* retain memory written every 100 samples */
#define RESTART_AT 1500    /* a warm restart from the last retain image */
#define RETUNE_AT 2000     /* slower moves, more move penalty */
#define RETAIN_BYTES 16384 /* the retain area reserved for the controller */

static int failures = 0;

static void check(int ok, const char *what) {
    if (!ok) {
        printf("CHECK FAILED: %s\n", what);
        ++failures;
    }
}

/* The simulated plant: y(k+1) = a y(k) + (1 - a) f(u(k - 3)),
 * f(u) = u (0.5 + u) / 1.5, a first-order lag with a dead time of 3 samples
 * and a static nonlinearity (a valve with a quadratic characteristic). */
typedef struct {
    double y;
    double line[4];
} Plant;

static void plant_apply(Plant *p, double u) {
    const double a = 0.9;
    const double ud = p->line[3];
    memmove(&p->line[1], &p->line[0], 3 * sizeof p->line[0]);
    p->line[0] = u;
    p->y = a * p->y + (1.0 - a) * ud * (0.5 + ud) / 1.5;
}

static double setpoint_at(int k) {
    static const double levels[] = {0.2, 0.6, 0.4, 0.8, 0.3};
    return levels[(k / 500) % 5];
}

/* One task cycle: read the measurement with its quality and the operating
 * mode, run the controller, write the output. MANUAL hands the applied input
 * (the operator's value) to the controller, which tracks it. */
static FhgpcStatus cycle(FhgpcController *c, Plant *p, int k, FhgpcStepOutput *out) {
    FhgpcStepInput in;
    FhgpcStatus st;
    in.struct_size = sizeof in;
    fhgpc_step_input_default(&in);
    in.setpoint = setpoint_at(k);
    in.y = p->y;
    in.y_quality = (k >= BAD_FROM && k < BAD_UNTIL) ? FHGPC_QUALITY_BAD : FHGPC_QUALITY_GOOD;
    in.mode = k < MANUAL_UNTIL ? FHGPC_MODE_MANUAL : FHGPC_MODE_AUTO;
    if (k < MANUAL_UNTIL) {
        in.u_applied = 0.3; /* the operator's manual output */
    }
    out->struct_size = sizeof *out;
    fhgpc_step_output_default(out);
    st = fhgpc_controller_step_ex(c, &in, out);
    plant_apply(p, out->u);
    return st;
}

/* Writes the controller's state into the retain area; its length is kept
 * beside it (the image checks itself: a torn write fails to load). */
static size_t save_retain(const FhgpcController *c, unsigned char *retain) {
    size_t written = 0;
    FhgpcStatus st = fhgpc_controller_save(c, retain, RETAIN_BYTES, &written);
    check(st == FHGPC_STATUS_OK, "the state fits the retain area");
    return written;
}

static FhgpcConfig loop_config(void) {
    FhgpcConfig cfg;
    cfg.struct_size = sizeof cfg;
    fhgpc_config_default(&cfg);
    cfg.n_sets = 6;
    cfg.u_min = 0.0;
    cfg.u_max = 1.0;
    cfg.du_max = 0.2;
    cfg.nd = 3;
    cfg.hp = 10;
    cfg.hc = 2;
    cfg.lambda = 0.1;
    cfg.dv_max = 0.1;
    return cfg;
}

int main(void) {
    static unsigned char retain[RETAIN_BYTES];
    size_t retain_len = 0;
    Plant plant = {0.0, {0.0, 0.0, 0.0, 0.0}}, plant_at_save = plant;
    FhgpcController *c = NULL, *restored = NULL;
    FhgpcConfig cfg = loop_config();
    FhgpcStepOutput out;
    double u_last = 0.0, worst_settle = 0.0, worst_rate = 0.0;
    int k, k_saved = 0, restart_mismatch = 0, bad_held = 1;
    char msg[256];

    if (fhgpc_controller_new(&cfg, &c) != FHGPC_STATUS_OK) {
        fhgpc_last_error_message(msg, sizeof msg);
        printf("fhgpc_controller_new: %s\n", msg);
        return 1;
    }
    for (k = 0; k < N_SAMPLES; ++k) {
        FhgpcStatus st;
        if (k == RESTART_AT) {
            /* The power cycle: the restarted task loads the last retain
             * image; the process has moved on meanwhile, so the twin that
             * kept running is replayed from the same point to compare. */
            check(fhgpc_controller_load(retain, retain_len, &restored) == FHGPC_STATUS_OK,
                  "the retain image loads");
            {
                Plant p_twin = plant_at_save;
                int j;
                for (j = k_saved; j < RESTART_AT; ++j) {
                    FhgpcStepOutput o;
                    cycle(restored, &p_twin, j, &o);
                }
                restart_mismatch = memcmp(&p_twin, &plant, sizeof plant) != 0;
            }
            fhgpc_controller_free(c);
            c = restored;
        }
        if (k == RETUNE_AT) {
            /* An operator's change in service: slower and smoother moves. */
            cfg.du_max = 0.02;
            cfg.lambda = 0.5;
            check(fhgpc_controller_retune(c, &cfg, NULL) == FHGPC_STATUS_OK, "the retune");
        }
        st = cycle(c, &plant, k, &out);
        if (st != FHGPC_STATUS_OK && st != FHGPC_STATUS_TIME_LIMIT) {
            fhgpc_last_error_message(msg, sizeof msg);
            printf("sample %d: %s (%s)\n", k, fhgpc_status_str(st), msg);
            ++failures;
        }
        if (k > BAD_FROM && k < BAD_UNTIL) {
            bad_held &= out.u == u_last && (out.flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0;
        }
        if (k == MANUAL_UNTIL) {
            check(fabs(out.u - u_last) <= 0.2 + 1e-12, "MANUAL -> AUTO within du_max");
        }
        if (k > RETUNE_AT && fabs(out.u - u_last) > worst_rate) {
            worst_rate = fabs(out.u - u_last);
        }
        /* The error at the end of each set-point level after the first. */
        if (k >= 1000 && k % 500 == 499 && fabs(setpoint_at(k) - plant.y) > worst_settle) {
            worst_settle = fabs(setpoint_at(k) - plant.y);
        }
        u_last = out.u;
        if ((k + 1) % RETAIN_EVERY == 0 && k + 1 <= RESTART_AT - 50) {
            retain_len = save_retain(c, retain);
            k_saved = k + 1;
            plant_at_save = plant;
        }
    }
    check(bad_held, "BAD quality holds the output and flags the rejection");
    check(!restart_mismatch, "the restart continues bit for bit");
    check(worst_settle < 5e-3, "every level from sample 1000 on settles within 0.005");
    check(worst_rate <= 0.02 + 1e-12, "after the retune |du| <= the new du_max");
    printf("retain image %u bytes (saved at sample %d), restart %s\n", (unsigned)retain_len,
           k_saved, restart_mismatch ? "DIVERGED" : "bit-exact");
    printf("worst settling error %.2e, largest |du| after the retune %.4f\n", worst_settle,
           worst_rate);
    fhgpc_controller_free(c);
    printf("%s\n", failures ? "FAILED" : "cyclic task: all checks passed");
    return failures ? 1 : 0;
}
