/* driver_locate.h: what both integrators of driver.c share (included by
 * driver.c, not compiled alone; it uses driver_core.h's sizes NX, NZ, NG): the
 * guards' test (violated: g < -thr, armed or not) and
 * re-arming (rearm: a guard disarmed at a mode's entry is armed again once
 * it is >= 0), the divergence test (diverged: a rate above vmax or a
 * non-finite entry), and the event location (locate: Illinois' regula falsi
 * on the time into a step, to 1e-11 s, on the integrator's own continuation
 * of the step, wt_advance; walktune.sim.guards.locate is its Python
 * reference). The guards are the current contact mode's gaps, forces and
 * blends (their thresholds thr: walktune.sim.guards).
 */

/* guard i is the gap of a point the mode does not hold (an arrival) */
static int is_arrival(int i, int act) { return i < 6 && !((act >> i) & 1); }

/* --- what both integrators share: the guards' test and arming, event
 * location, the divergence test --------------------------------------- */

/* how many guards g (NG) are violated (g < -thr: *nviol) and how many of
 * those are armed (the return value) */
static int violated(const double *g, const double *thr, const double *armed, int *nviol) {
    int i, n = 0, na = 0;
    for (i = 0; i < NG; i++)
        if (g[i] < -thr[i]) {
            n++;
            if (armed[i] != 0.0) na++;
        }
    *nviol = n;
    return na;
}

/* a guard disarmed at a mode's entry is armed again once it is >= 0 */
static void rearm(const double *g, double *armed) {
    int i;
    for (i = 0; i < NG; i++)
        if (g[i] >= 0.0) armed[i] = 1.0;
}

/* divergence: a rate of x (NX) above vmax, or a non-finite entry */
static int diverged(const double *x, double vmax) {
    double vm = 0.0, s = 0.0;
    int i;
    for (i = 0; i < NX; i++) s += x[i];
    for (i = 9; i < NX; i++) vm = fabs(x[i]) > vm ? fabs(x[i]) : vm;
    return !(vm <= vmax) || !isfinite(s);
}

/* z (NZ) and the guards g (NG) a time tau into the step being searched:
 * the integrator's own continuation of the step (0 on success) */
typedef int (*wt_advance)(void *ctx, double tau, double *z, double *g);

/* The earliest crossing of a violated guard's threshold in (0, h] of a step
 * from z0 (walktune.sim.guards.locate is its Python reference): Illinois'
 * regula falsi on the time into the step, to 1e-11 s. The guards searched
 * are those armed and violated in gsel; zh and gh are the state and guards
 * at the step's end. The located state goes to ev (NZ): just before the
 * crossing when the guard that fired (*fired) is a gap (an arrival: the
 * impact then applies at the surface), just after it for a force or blend
 * guard (so that the new mode sees its sign change); its time into the
 * step to *tau. Returns 1 if a kernel failed, else 0. */
static int locate(wt_advance advance, void *ctx, double h, const double *z0, const double *zh, const double *gsel,
                  const double *gh, const double *thr, const double *armed, int act, double *ev, int *fired,
                  double *tau, int *evals) {
    double lo = 0.0, hi = h, flo = 1.0, fhi = INFINITY, f, t, zlo[NZ], zhi[NZ], zt[NZ], gt[NG];
    int ihi = -1, side = 0, it, vi[NG], nv = 0, i;
    for (i = 0; i < NG; i++)
        if (gsel[i] < -thr[i] && armed[i] != 0.0) vi[nv++] = i;
    for (i = 0; i < nv; i++) {
        double v = (gh[vi[i]] + thr[vi[i]]) / thr[vi[i]];
        if (v < fhi) { fhi = v; ihi = vi[i]; }
    }
    memcpy(zlo, z0, sizeof zlo);
    memcpy(zhi, zh, sizeof zhi);
    if (fhi > 0) { /* not violated at the step's end after all */
        *tau = hi;
        *fired = ihi;
        memcpy(ev, zhi, sizeof zhi);
        return 0;
    }
    for (it = 0; it < 60 && hi - lo >= 1e-11; it++) {
        int j = -1;
        t = fhi != flo ? hi - fhi * (hi - lo) / (fhi - flo) : 0.5 * (lo + hi);
        if (!(lo < t && t < hi)) t = 0.5 * (lo + hi);
        if (advance(ctx, t, zt, gt)) return 1;
        (*evals)++;
        f = INFINITY;
        for (i = 0; i < nv; i++) {
            double v = (gt[vi[i]] + thr[vi[i]]) / thr[vi[i]];
            if (v < f) { f = v; j = vi[i]; }
        }
        if (f > 0) {
            lo = t; flo = f; memcpy(zlo, zt, sizeof zlo);
            if (side == -1) fhi *= 0.5;
            side = -1;
        } else {
            hi = t; fhi = f; ihi = j; memcpy(zhi, zt, sizeof zhi);
            if (side == 1) flo *= 0.5;
            side = 1;
        }
    }
    if (is_arrival(ihi, act)) { *tau = lo; memcpy(ev, zlo, sizeof zlo); }
    else { *tau = hi; memcpy(ev, zhi, sizeof zhi); }
    *fired = ihi;
    return 0;
}
