/* driver_fixed.c: the fixed classical RK4 steps of driver.c (io->dt > 0;
 * included by driver.c, not compiled alone; only the generic libraries,
 * compiled with WT_FIXED, hold their kernels wt_step and wt_probe): each
 * step of the flow of the current contact mode (eq. (7) with the mode's
 * rows of eq. (3)) is one kernel call; the guards' arming, the divergence
 * test and the event location are driver_locate.h's, as for the
 * Dormand-Prince steps (drive_fixed, called by driver.c's WT_DRIVE).
 */
#ifdef WT_FIXED
/* --- fixed steps (io->dt > 0): classical RK4 ------------------------------
 * Each step of dt (cut at t_stop) from x is one call of the kernel wt_step:
 * the state after it, and the guards and aux at x. The guards are tested at
 * the step's start, so an event found there lies in the step before it (the
 * workspace's prev with io->t_prev, io->h_prev: kept between calls, also
 * across a stop time, where p may have changed), and is located on RK4
 * steps of tau from that step's start (wt_probe: the state after tau and
 * the guards there). The samples are the steps' starts with the aux there
 * (the caller records the final state). Where every guard is armed, runs of
 * io->multi whole steps of dt are taken when the run ends by t_stop (within
 * 1e-12 s) and the buffers hold it: the rule the multi-step kernels
 * (integrator.MULTI) were called by, kept so that fixed-step rollouts stay
 * bit for bit what they were (a run's last step is not cut at t_stop). */

/* one RK4 kernel call (wt_step or wt_probe) of h from x (NX) */
static int rk4_call(wt_call *c, const double *x, const double *p, double h, double *xn, double *g, double *aux) {
    c->arg[0] = x;
    c->arg[1] = p;
    c->arg[2] = &h;
    c->res[0] = xn;
    c->res[1] = g;
    c->res[2] = aux;
    return c->f(c->arg, c->res, c->iw, c->w, 0);
}

/* the fixed step's continuation: an RK4 step of tau from its start, the guards there */
typedef struct {
    wt_ws *ws;
    const double *z0, *p;
} wt_rk4_step;

static int rk4_advance(void *ctx, double tau, double *zt, double *g) {
    wt_rk4_step *d = ctx;
    double aux[NAUX];
    memcpy(zt + NX, d->z0 + NX, sizeof(double) * (NZ - NX)); /* the work integrals are not integrated */
    return rk4_call(&d->ws->probe, d->z0, d->p, tau, zt, g, aux);
}

static int all_armed(const double *armed) {
    int i;
    for (i = 0; i < NG; i++)
        if (armed[i] == 0.0) return 0;
    return 1;
}

/* WT_DRIVE's loop with fixed steps (its arguments; kz is not used) */
static int drive_fixed(wt_ws *ws, wt_io *io, double *z, const double *p, const double *thr, double *armed, double *T,
                       double *Z, double *AUXS, double *ev) {
    const int nmax = io->nmax, act = io->act, multi = io->multi;
    const double dt = io->dt, t_stop = io->t_stop, vmax = io->vmax;
    double t = io->t, zn[NZ], g[NG], aux[NAUX], xdot[NX];
    int n = 0, code = 0, accepted = 0, evals = 0, run = 0;
    memcpy(zn + NX, z + NX, sizeof(double) * (NZ - NX));
    for (;;) {
        double h;
        int nviol, armed_viol;
        if (run == 0) {
            if (t_stop <= t + 1e-12) { code = 0; break; }
            if (n >= nmax) { code = 2; break; }
            if (multi > 0 && all_armed(armed) && t + multi * dt <= t_stop + 1e-12 && n + multi < nmax) run = multi;
        }
        if (run > 0) {
            h = dt;
            run--;
        } else
            h = t_stop - t < dt ? t_stop - t : dt;
        if (rk4_call(&ws->step, z, p, h, zn, g, aux)) { code = -1; break; }
        evals += 4;
        armed_viol = violated(g, thr, armed, &nviol);
        if (nviol && !armed_viol && io->entry_inconsistent) io->inconsistent_time += h;
        rearm(g, armed);
        if (armed_viol) {
            if (io->has_prev) { /* in the step before: from prev */
                wt_rk4_step d = {ws, ws->prev, p};
                double zh[NZ], gh[NG], tau;
                int fired;
                if (rk4_advance(&d, io->h_prev, zh, gh)) { code = -1; break; }
                evals += 5;
                if (locate(rk4_advance, &d, io->h_prev, ws->prev, zh, g, gh, thr, armed, act, ev, &fired, &tau,
                           &evals)) {
                    code = -1;
                    break;
                }
                if (eval_at(ws, ev, p, xdot, ev + NZ, ev + NZ + NG)) { code = -1; break; }
                evals++;
                io->t_event = io->t_prev + tau;
                io->tau = tau;
                io->fired = fired;
            } else { /* at the first step of a mode: the event is at its start, x (not located: fired -1) */
                memcpy(ev, z, sizeof(double) * NZ);
                memcpy(ev + NZ, g, sizeof g);
                memcpy(ev + NZ + NG, aux, sizeof aux);
                io->t_event = t;
                io->tau = 0.0;
                io->fired = -1;
            }
            io->has_prev = 0;
            code = 1;
            break;
        }
        T[n] = t;
        memcpy(Z + (size_t)n * NZ, z, sizeof zn);
        memcpy(AUXS + (size_t)n * NAUX, aux, sizeof aux);
        n++;
        if (diverged(zn, vmax)) { code = 3; break; }
        memcpy(ws->prev, z, sizeof zn);
        io->t_prev = t;
        io->h_prev = h;
        io->has_prev = 1;
        memcpy(z, zn, sizeof zn);
        t += h;
        accepted++;
    }
    io->t = t;
    io->n = n;
    io->accepted += accepted;
    io->evals += evals;
    return code;
}
#endif

/* io->dt > 0: the fixed RK4 steps where this library has their kernels (WT_FIXED), else -2 (a library
 * specialized to a mode); WT_DRIVE's and hold_drive's (driver_hold.c) fixed-step branch */
static int fixed_steps(wt_ws *ws, wt_io *io, double *z, const double *p, const double *thr, double *armed, double *T,
                       double *Z, double *AUXS, double *ev) {
#ifdef WT_FIXED
    return drive_fixed(ws, io, z, p, thr, armed, T, Z, AUXS, ev);
#else
    (void)ws, (void)io, (void)z, (void)p, (void)thr, (void)armed, (void)T, (void)Z, (void)AUXS, (void)ev;
    return -2;
#endif
}
