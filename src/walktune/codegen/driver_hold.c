/* driver_hold.c: the held flow between the sampled controller's instants
 * (the 'held' libraries, compiled with WT_HELD; included by
 * driver_sampled.c, not compiled alone; it uses driver_core.h's sizes, calls and
 * driver_loop.h): Bogacki-Shampine 3(2) steps of the plant's flow
 * (eq. (7) with the mode's rows of eq. (3)) under the held torques of p,
 * in the adaptive loop of driver.c's Dormand-Prince steps (adaptive_drive,
 * driver_loop.h: the same error control, rejection, guards and event
 * location), with this pair's kernel wt_bs, its controller exponent -1/3
 * and the cubic Hermite dense output of the step.
 *
 * Why a lower-order pair here: a hold is short (1 ms at 1 kHz) and the
 * torques jump at nearly every sample instant, so FSAL is lost at every
 * hold and a Dormand-Prince step costs 7 flow evaluations per hold, at an
 * error far below the tolerance (its local error is O(h^6)). The
 * Bogacki-Shampine step costs 4 (the first stage at the hold's start, two
 * inner stages, and the FSAL stage at the end, which also gives the guards
 * and aux there), with the same tolerances and the same rejection, so a
 * hard hold still subdivides (its step size control at the pair's order:
 * the factor 0.9 err^(-1/3)). The continuous rollouts (driver.c) keep
 * Dormand-Prince. Fixed steps (io->dt > 0) are WT_DRIVE's.
 */
#ifdef WT_HELD
#include "driver_loop.h" /* the adaptive loop (already read by driver.c) */

extern int WT_FN(bs)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(bs)(wt_int *, wt_int *, wt_int *, wt_int *);

#define HOLD_NSTAGE 4
#if HOLD_NSTAGE > NSTAGE
#error "driver_hold.c: the held pair has more stages than adaptive_drive's buffer (NSTAGE)"
#endif

/* the cubic Hermite dense output of a Bogacki-Shampine step (the P matrix
 * of scipy's RK23, rows k1..k4, columns theta^1..theta^3) */
static const double P_HOLD[HOLD_NSTAGE][3] = {
    {1.0, -4.0 / 3.0, 5.0 / 9.0},
    {0.0, 1.0, -2.0 / 3.0},
    {0.0, 4.0 / 3.0, -8.0 / 9.0},
    {0.0, -1.0, 1.0},
};

/* z(t0 + tau) on the dense output of the step z0 -> (h, stages K (NZ x 4, column-major)) */
static void hold_dense(const double *z0, const double *K, double h, double tau, double *out) {
    double th = tau / h, b[HOLD_NSTAGE];
    int j, i;
    for (j = 0; j < HOLD_NSTAGE; j++) b[j] = h * th * (P_HOLD[j][0] + th * (P_HOLD[j][1] + th * P_HOLD[j][2]));
    for (i = 0; i < NZ; i++) {
        double s = z0[i];
        for (j = 0; j < HOLD_NSTAGE; j++) s += b[j] * K[j * NZ + i];
        out[i] = s;
    }
}

static int hold_advance(void *ctx, double tau, double *zt, double *g) {
    wt_dense_step *d = ctx;
    double xdot[NX], aux[NAUX];
    hold_dense(d->z, d->K, d->h, tau, zt);
    return eval_at(d->ws, zt, d->p, xdot, g, aux);
}

/* As WT_DRIVE (its arguments, codes and io), with Bogacki-Shampine steps (the call c_bs of the kernel
 * wt_bs) instead of Dormand-Prince's, at io's tolerances (rtol, atol, atol_rate, wtol) times tol
 * (walktune.sim.sampled.HOLD_TOLERANCE); fixed steps (io->dt > 0) are driver_fixed.c's fixed_steps, as WT_DRIVE's. */
static int hold_drive(wt_ws *ws, wt_call *c_bs, double tol, wt_io *io, double *z, double *kz, const double *p,
                      const double *thr, double *armed, double *T, double *Z, double *AUXS, double *ev) {
    /* Bogacki-Shampine 3(2): its kernel wt_bs, 4 stages, the factor 0.9 err^(-1/3), the cubic Hermite output */
    const wt_pair pair = {c_bs, HOLD_NSTAGE, -1.0 / 3.0, hold_advance};
    const wt_tols tols = {tol * io->rtol, tol * io->atol, tol * io->atol_rate, tol * io->wtol};
    if (io->dt > 0.0) return fixed_steps(ws, io, z, p, thr, armed, T, Z, AUXS, ev);
    return adaptive_drive(&pair, &tols, ws, io, z, kz, p, thr, armed, T, Z, AUXS, ev);
}
#endif
