/* driver_loop.h: the adaptive step loop of both integrators (included by
 * driver.c after driver_locate.h, not compiled alone; it uses driver_core.h's
 * sizes, calls and driver_locate.h). driver.c's Dormand-Prince 5(4) loop
 * (WT_DRIVE) and driver_hold.c's Bogacki-Shampine 3(2) loop of the held
 * flow (hold_drive) are this one loop, adaptive_drive, with another
 * embedded pair (wt_pair): they differ in the step kernel (and so its
 * number of stages), the exponent of the step-size controller and the
 * dense output the event location searches. The rest is the same lines for
 * both: the error norm, the rejection, the guards' test at a step's end and
 * the event location (driver_locate.h), the re-arming, the recording of the
 * accepted steps, the divergence test and the next step's size. The
 * tolerances are the caller's (the held flow's are io's times a factor).
 * Included by driver.c and by driver_hold.c (the guard: once in the unit).
 */
#ifndef WT_DRIVER_LOOP_H
#define WT_DRIVER_LOOP_H

/* a step's continuation for the event location (wt_advance's ctx): the
 * step from z (kz: dz/dt at z) of size h, its stages K (NZ x the pair's
 * stages, column-major), the kernels' parameters p */
typedef struct {
    wt_ws *ws;
    const double *z, *K, *p;
    double h;
} wt_dense_step;

/* an embedded FSAL pair as the loop steps it: its step kernel (arguments z,
 * kz, p, h; results zn, the error estimate ze, kn = dz/dt at zn, the stages
 * K, the guards gn and aux at zn: walktune.codegen.integrator), its number
 * of stages (at most NSTAGE; a step costs nstage - 1 new flow evaluations),
 * the exponent -1/(q + 1) of the controller's factor 0.9 err^expo (q the
 * lower order of the pair), and its dense output with the guards there
 * (ctx: a wt_dense_step) */
typedef struct {
    wt_call *step;
    int nstage;
    double expo;
    wt_advance advance;
} wt_pair;

/* the error control's tolerances: relative, absolute on q, absolute on
 * qdot (rad/s), absolute on the work integrals (J; <= 0: not in the norm) */
typedef struct {
    double rtol, atol, atol_rate, wtol;
} wt_tols;

/* The adaptive loop: steps of the pair `pair` at the tolerances `tol` (its
 * arguments, codes and io otherwise those of WT_DRIVE, driver.c; the caller
 * has dealt with fixed steps, io->dt > 0). Always inlined into its two
 * callers, so that each is compiled with its pair's constants (stages,
 * exponent, dense output) in place, as a loop written out for it would be. */
static inline __attribute__((always_inline)) int adaptive_drive(const wt_pair *pair, const wt_tols *tol, wt_ws *ws, wt_io *io, double *z,
                                 double *kz, const double *p, const double *thr, double *armed, double *T, double *Z,
                                 double *AUXS, double *ev) {
    const int ng = NG, naux = NAUX, nmax = io->nmax, act = io->act, nstage = pair->nstage;
    const double rtol = tol->rtol, atol = tol->atol, hmax = io->hmax, hmin = io->hmin;
    const double vmax = io->vmax, t_stop = io->t_stop, wtol = tol->wtol, atol_rate = tol->atol_rate;
    const double expo = pair->expo;
    double t = io->t, h = io->h;
    wt_call *c_step = pair->step, *c_fq = &ws->fq;
    double zn[NZ], ze[NZ], kn[NZ], K[NZ * NSTAGE], xdot[NX];
    double g[NG], gn[NG], auxn[NAUX];
    int n = 0, code = 0, accepted = 0, rejected = 0, evals = 0, i;
    double hh, facmax = 10.0;
    if (io->fresh) {
        c_fq->arg[0] = z;
        c_fq->arg[1] = p;
        c_fq->res[0] = kz;
        if (c_fq->f(c_fq->arg, c_fq->res, c_fq->iw, c_fq->w, 0)) { code = -1; goto done; }
        evals++;
    }
    if (io->record_start && nmax > 0) {
        if (eval_at(ws, z, p, xdot, g, AUXS)) { code = -1; goto done; }
        evals++;
        T[0] = t;
        memcpy(Z, z, sizeof(double) * NZ);
        n = 1;
    }
    for (;;) {
        double err = 0.0, fac;
        int last = 0, nviol = 0, armed_viol = 0;
        if (n >= nmax) { code = 2; break; }
        if (t >= t_stop) { code = 0; break; }
        hh = h > hmax ? hmax : h;
        if (t + 1.0001 * hh >= t_stop) { hh = t_stop - t; last = 1; }
        c_step->arg[0] = z;
        c_step->arg[1] = kz;
        c_step->arg[2] = p;
        c_step->arg[3] = &hh;
        c_step->res[0] = zn;
        c_step->res[1] = ze;
        c_step->res[2] = kn;
        c_step->res[3] = K;
        c_step->res[4] = gn;
        c_step->res[5] = auxn;
        if (c_step->f(c_step->arg, c_step->res, c_step->iw, c_step->w, 0)) { code = -1; break; }
        evals += nstage - 1;
        for (i = 0; i < NX; i++) {
            double zi = fabs(z[i]) > fabs(zn[i]) ? fabs(z[i]) : fabs(zn[i]);
            double e = ze[i] / ((i < NX / 2 ? atol : atol_rate) + rtol * zi);
            err += e * e;
        }
        if (wtol > 0.0) {
            for (i = NX; i < NZ; i++) {
                double e = ze[i] / wtol;
                err += e * e;
            }
            err = sqrt(err / NZ);
        } else
            err = sqrt(err / NX);
        if (!(err <= 1.0)) { /* rejected (NaN too) */
            rejected++;
            fac = err == err ? 0.9 * pow(err, expo) : 0.2;
            if (fac < 0.2) fac = 0.2;
            h = hh * fac;
            facmax = 1.0;
            if (h < hmin) { code = 4; break; }
            continue;
        }
        /* accepted: the guards at the step's end */
        armed_viol = violated(gn, thr, armed, &nviol);
        if (nviol && !armed_viol && io->entry_inconsistent) io->inconsistent_time += hh;
        if (armed_viol) { /* locate the earliest crossing in (0, hh] on the dense output */
            wt_dense_step d = {ws, z, K, p, hh};
            double tau;
            int fired;
            if (locate(pair->advance, &d, hh, z, zn, gn, gn, thr, armed, act, ev, &fired, &tau, &evals)) {
                code = -1;
                break;
            }
            if (eval_at(ws, ev, p, xdot, ev + NZ, ev + NZ + ng)) { code = -1; break; }
            evals++;
            io->t_event = t + tau;
            io->tau = tau;
            io->fired = fired;
            code = 1;
            break;
        }
        rearm(gn, armed);
        accepted++;
        t = last ? t_stop : t + hh;
        memcpy(z, zn, sizeof zn);
        memcpy(kz, kn, sizeof kn);
        T[n] = t;
        memcpy(Z + (size_t)n * NZ, zn, sizeof zn);
        memcpy(AUXS + (size_t)n * naux, auxn, sizeof(double) * (size_t)naux);
        n++;
        if (diverged(zn, vmax)) { code = 3; break; }
        /* the next step (Hairer's controller at the pair's order; the step cut at a stop time keeps h) */
        fac = err > 0 ? 0.9 * pow(err, expo) : facmax;
        if (fac > facmax) fac = facmax;
        if (fac < 0.2) fac = 0.2;
        if (!last) h = hh * fac;
        facmax = 10.0;
    }
done:
    io->t = t;
    io->h = h;
    io->n = n;
    io->accepted += accepted;
    io->rejected += rejected;
    io->evals += evals;
    return code;
}
#endif
