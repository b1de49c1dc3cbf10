/* driver_hold.c: the held flow between the sampled controller's instants
 * (the 'held' libraries, compiled with WT_HELD; included by
 * driver_sampled.c, not compiled alone; it uses driver.c's sizes, calls and
 * driver_locate.h): Bogacki-Shampine 3(2) steps of the plant's flow
 * (eq. (7) with the mode's rows of eq. (3)) under the held torques of p,
 * with the error control, rejection, guards and event location of
 * driver.c's Dormand-Prince loop (WT_DRIVE), on the cubic Hermite dense
 * output of the step.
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
extern int WT_FN(bs)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(bs)(wt_int *, wt_int *, wt_int *, wt_int *);

#define HOLD_NSTAGE 4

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
 * (walktune.sim.sampled.HOLD_TOLERANCE); fixed steps (io->dt > 0) are WT_DRIVE's own. */
static int hold_drive(wt_ws *ws, wt_call *c_bs, double tol, wt_io *io, double *z, double *kz, const double *p,
                      const double *thr, double *armed, double *T, double *Z, double *AUXS, double *ev) {
    const int ng = NG, naux = NAUX, nmax = io->nmax, act = io->act;
    const double rtol = tol * io->rtol, atol = tol * io->atol, hmax = io->hmax, hmin = io->hmin;
    const double vmax = io->vmax, t_stop = io->t_stop, wtol = tol * io->wtol, atol_rate = tol * io->atol_rate;
    double t = io->t, h = io->h;
    wt_call *c_fq = &ws->fq;
    double zn[NZ], ze[NZ], kn[NZ], K[NZ * HOLD_NSTAGE], xdot[NX];
    double g[NG], gn[NG], auxn[NAUX];
    int n = 0, code = 0, accepted = 0, rejected = 0, evals = 0, i;
    double hh, facmax = 10.0;
    if (io->dt > 0.0) return WT_DRIVE(ws, io, z, kz, p, thr, armed, T, Z, AUXS, ev);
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
        c_bs->arg[0] = z;
        c_bs->arg[1] = kz;
        c_bs->arg[2] = p;
        c_bs->arg[3] = &hh;
        c_bs->res[0] = zn;
        c_bs->res[1] = ze;
        c_bs->res[2] = kn;
        c_bs->res[3] = K;
        c_bs->res[4] = gn;
        c_bs->res[5] = auxn;
        if (c_bs->f(c_bs->arg, c_bs->res, c_bs->iw, c_bs->w, 0)) { code = -1; break; }
        evals += HOLD_NSTAGE - 1;
        for (i = 0; i < NX; i++) {  /* the error norm of WT_DRIVE */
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
            fac = err == err ? 0.9 * pow(err, -1.0 / 3.0) : 0.2;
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
            if (locate(hold_advance, &d, hh, z, zn, gn, gn, thr, armed, act, ev, &fired, &tau, &evals)) {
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
        /* the next step (the pair's order: 0.9 err^(-1/3); the step cut at a stop time keeps h) */
        fac = err > 0 ? 0.9 * pow(err, -1.0 / 3.0) : facmax;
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
