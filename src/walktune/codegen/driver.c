/* walktune's adaptive integrator driver (hand-written, compiled together
 * with one variant's CasADi-generated kernels; see walktune/sim/kernels.py
 * and walktune/sim/adaptive.py).
 *
 * Dormand-Prince 5(4) with error control (FSAL; Shampine's quartic dense
 * output), stepping the flow of the current contact mode (eq. (7) with the
 * mode's rows of eq. (3)) until
 *   0: the stop time is reached (a breakpoint: push edge, window start, end),
 *   1: an armed guard is violated at the end of an accepted step: the event
 *      is then located on the dense output (Illinois' regula falsi, to
 *      1e-11 s) exactly as walktune.sim.guards.locate does it,
 *   2: the sample buffer is full (the caller checks its budgets, then calls
 *      again),
 *   3: the state diverged (non-finite, or a rate above vmax),
 *   4: the step size fell below hmin.
 * With io->dt > 0 it steps fixed classical RK4 steps of dt instead (the
 * generic libraries only, compiled with WT_FIXED: their wt_step and
 * wt_probe kernels; see driver_fixed.c), with the same codes, the same
 * guards' arming, the same divergence test and the same event location.
 * The integrated vector z (NZ) is the state x (NX: q, qdot) followed by the
 * work integrals (quadrature states: positive and absolute joint work,
 * positive element work, J); the error norm uses x, and the work integrals
 * with the absolute tolerance wtol (J) if wtol > 0.
 *
 * WT_V must be defined (-DWT_V=joints): the variant whose functions
 * wt_dp_WT_V, wt_fq_WT_V and wt_eval_WT_V this file calls.
 * The scalars in and out of a call are the struct wt_io and the sizes are
 * WT_NX, WT_NG, ...: both from the header wt_driver_io.h, generated from
 * walktune.codegen.driver_io.DRIVER_IO next to the kernels' C.
 * Reentrant: a call's work buffers are in the workspace its caller holds
 * (wt_ws_new_WT_V / wt_ws_free_WT_V, one per rollout), so rollouts may run
 * in several threads at once.
 *
 * One translation unit in seven files (the pieces are #included here, not
 * compiled alone; every one is part of the libraries' names,
 * walktune.codegen.toolchain.DRIVER_SOURCES). Each piece uses only what the
 * pieces included before it define, so the names flow one way:
 *   driver_core.h     the kernels' declarations and calls, the sizes, the
 *                     workspace, the Dormand-Prince pair's dense output;
 *   driver.c          the Dormand-Prince driver (WT_DRIVE), the library's
 *                     entry points (sizes, io_field, ws_new, ws_free);
 *   driver_locate.h   what all integrators share: the guards' test and
 *                     arming, the divergence test, the event location;
 *   driver_loop.h     the adaptive step loop of both embedded pairs
 *                     (adaptive_drive: error control, rejection, guards,
 *                     recording), a pair given by its kernel, stages,
 *                     controller exponent and dense output (wt_pair);
 *   driver_fixed.c    the fixed RK4 steps (WT_FIXED: drive_fixed);
 *   driver_sampled.c  the sampled controller (WT_HELD: the sensors, eq. (13)'s
 *                     QP of the torques of eq. (15), the delay FIFO, the loop
 *                     over the samples), with driver_hold.c, the held flow's
 *                     Bogacki-Shampine pair in the same adaptive loop.
 */
#include "driver_core.h"
#include "driver_locate.h"
#include "driver_loop.h"

/* the Dormand-Prince step's continuation: its dense output, and the guards there */
static int dense_advance(void *ctx, double tau, double *zt, double *g) {
    wt_dense_step *d = ctx;
    double xdot[NX], aux[NAUX];
    dense(d->z, d->K, d->h, tau, zt);
    return eval_at(d->ws, zt, d->p, xdot, g, aux);
}

#include "driver_fixed.c" /* fixed RK4 steps (WT_FIXED), fixed_steps */

/* the struct wt_io as this file was compiled: sizeof(wt_io) for i = -1, else
 * field i's name, offset and size (NULL past the last field) */
const char *WT_FN(io_field)(int i, wt_int *offset, wt_int *size) {
    if (i == -1) {
        *offset = 0;
        *size = (wt_int)sizeof(wt_io);
        return "wt_io";
    }
    if (i < 0 || i >= WT_IO_NFIELDS) return NULL;
    *offset = (wt_int)WT_IO_FIELDS[i].offset;
    *size = (wt_int)WT_IO_FIELDS[i].size;
    return WT_IO_FIELDS[i].name;
}

/* the sizes this file was compiled for: NX, NQ, NZ, NSTAGE, NG, NAUX, NP */
int WT_FN(sizes)(wt_int *out) {
    out[0] = WT_NX;
    out[1] = WT_NQ;
    out[2] = WT_NZ;
    out[3] = WT_NSTAGE;
    out[4] = WT_NG;
    out[5] = WT_NAUX;
    out[6] = WT_NP;
    return 7;
}

/* a new workspace (NULL if out of memory), and its release */
void WT_FN(ws_free)(wt_ws *ws) {
    if (!ws) return;
    wt_release(&ws->dp);
    wt_release(&ws->fq);
    wt_release(&ws->eval);
#ifdef WT_HELD
    wt_release(&ws->ctrl);
#endif
#ifdef WT_FIXED
    wt_release(&ws->step);
    wt_release(&ws->probe);
#endif
    free(ws);
}

wt_ws *WT_FN(ws_new)(void) {
    wt_ws *ws = calloc(1, sizeof(wt_ws));
    if (!ws) return NULL;
    if (wt_init(&ws->dp, WT_FN(dp), WT_WORK(dp)) || wt_init(&ws->fq, WT_FN(fq), WT_WORK(fq)) ||
        wt_init(&ws->eval, WT_FN(eval), WT_WORK(eval))) {
        WT_FN(ws_free)(ws);
        return NULL;
    }
#ifdef WT_HELD
    if (wt_init(&ws->ctrl, WT_FN(ctrl), WT_WORK(ctrl))) {
        WT_FN(ws_free)(ws);
        return NULL;
    }
#endif
#ifdef WT_FIXED
    if (wt_init(&ws->step, WT_FN(step), WT_WORK(step)) || wt_init(&ws->probe, WT_FN(probe), WT_WORK(probe))) {
        WT_FN(ws_free)(ws);
        return NULL;
    }
#endif
    return ws;
}

#define WT_DRIVE WT_FN(drive)

/* ws: a workspace of wt_ws_new (one call at a time uses it); io in/out; z
 * (NZ) and kz (NZ, dz/dt at z) in/out; p (NP): kernel parameters; thr (NG): guard thresholds; armed (NG, 0/1) in/out; T (nmax),
 * Z (nmax x NZ), AUXS (nmax x NAUX): samples (the step ends; with
 * record_start also z itself first); ev (NZ + NG + NAUX): the event's state,
 * guards and aux (code 1). Returns the code of the header comment, -1 if a
 * kernel failed, -2 for fixed steps in a library without them. */
int WT_DRIVE(wt_ws *ws, wt_io *io, double *z, double *kz, const double *p, const double *thr, double *armed, double *T,
             double *Z, double *AUXS, double *ev) {
    /* Dormand-Prince 5(4): its kernel wt_dp, 7 stages, the factor 0.9 err^(-1/5), Shampine's dense output */
    const wt_pair pair = {&ws->dp, NSTAGE, -0.2, dense_advance};
    const wt_tols tol = {io->rtol, io->atol, io->atol_rate, io->wtol};
    if (io->dt > 0.0) return fixed_steps(ws, io, z, p, thr, armed, T, Z, AUXS, ev);
    return adaptive_drive(&pair, &tol, ws, io, z, kz, p, thr, armed, T, Z, AUXS, ev);
}

#include "driver_sampled.c" /* the sampled controller (WT_HELD) */
