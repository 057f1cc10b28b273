/*
 * A handle around one DAQP workspace, so that the benchmark binds five
 * functions of scalars and pointers instead of mirroring DAQPWorkspace (whose
 * layout differs between DAQP versions) in Rust.
 *
 * The problem arrays (H, f, A, bupper, blower) are owned by the caller and
 * must stay in place: the caller rewrites f and the bounds, then calls
 * daqp_shim_update.
 */
#include <stdlib.h>
#include <string.h>
#include "api.h"

typedef struct {
    DAQPWorkspace work;
    DAQPProblem qp;
    DAQPResult res;
    int *sense;      /* the problem's sense (all zero: inequalities) */
    int *saved;      /* a working set kept by daqp_shim_save_ws */
} DaqpShim;

/* Sets up the workspace (factorises H, normalises the rows); NULL on failure.
 * ms of the m constraints are simple bounds; A is (m - ms) x n row-major. */
DaqpShim *daqp_shim_new(int n, int m, int ms, double *H, double *f, double *A,
                        double *bupper, double *blower, double primal_tol, double *x, double *lam) {
    DaqpShim *s = calloc(1, sizeof *s);
    if (s == NULL) return NULL;
    s->sense = calloc((size_t)m, sizeof(int));
    s->saved = calloc((size_t)m, sizeof(int));
    s->qp = (DAQPProblem){n, m, ms, H, f, A, bupper, blower, s->sense, NULL, 0, 0};
    allocate_daqp_settings(&s->work);
    if (primal_tol > 0) s->work.settings->primal_tol = primal_tol;
    if (setup_daqp(&s->qp, &s->work, NULL) < 0) {
        free(s->sense);
        free(s->saved);
        free(s);
        return NULL;
    }
    s->res.x = x;
    s->res.lam = lam;
    return s;
}

/* f, bupper and blower were rewritten in place: form the LDP's v and d. */
int daqp_shim_update(DaqpShim *s) {
    return daqp_update_ldp(DAQP_UPDATE_v + DAQP_UPDATE_d, &s->work, &s->qp);
}

/* As daqp_shim_update, and start from the working set kept by daqp_shim_save_ws. */
int daqp_shim_update_warm(DaqpShim *s) {
    s->qp.sense = s->saved;
    int flag = daqp_update_ldp(DAQP_UPDATE_v + DAQP_UPDATE_d + DAQP_UPDATE_sense, &s->work, &s->qp);
    s->qp.sense = s->sense;
    return flag;
}

/* Empties the working set (the next solve is cold). */
void daqp_shim_cold(DaqpShim *s) { daqp_deactivate_constraints(&s->work); }

/* Keeps the working set of the last solve. */
void daqp_shim_save_ws(DaqpShim *s) { memcpy(s->saved, s->work.sense, (size_t)s->qp.m * sizeof(int)); }

/* Solves; x and lam (given to daqp_shim_new) receive the answer. Returns the exit flag. */
int daqp_shim_solve(DaqpShim *s) {
    daqp_solve(&s->res, &s->work);
    return s->res.exitflag;
}

int daqp_shim_iterations(const DaqpShim *s) { return s->res.iter; }

void daqp_shim_free(DaqpShim *s) {
    if (s == NULL) return;
    free_daqp_workspace(&s->work);
    free_daqp_ldp(&s->work);
    free(s->sense);
    free(s->saved);
    free(s);
}
