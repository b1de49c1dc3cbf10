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
 * wt_probe kernels; see "fixed steps" below), with the same codes, the same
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
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "wt_driver_io.h"

typedef long long int wt_int;
#define WT_CAT2(a, b) a##b
#define WT_CAT(a, b) WT_CAT2(a, b)
#define WT_FN(kind) WT_CAT(WT_CAT(wt_, kind), WT_CAT(_, WT_V))
#define WT_WORK(kind) WT_CAT(WT_FN(kind), _work)

typedef int (*wt_fun)(const double **, double **, wt_int *, double *, int);
typedef int (*wt_work)(wt_int *, wt_int *, wt_int *, wt_int *);
extern int WT_FN(dp)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(dp)(wt_int *, wt_int *, wt_int *, wt_int *);
extern int WT_FN(fq)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(fq)(wt_int *, wt_int *, wt_int *, wt_int *);
extern int WT_FN(eval)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(eval)(wt_int *, wt_int *, wt_int *, wt_int *);

/* sizes (generated: wt_driver_io.h) */
#define NX WT_NX
#define NZ WT_NZ
#define NSTAGE WT_NSTAGE
#define NG WT_NG
#define NAUX WT_NAUX
#if NZ != NX + WT_NQ
#error "wt_driver_io.h: NZ is not NX + NQ"
#endif

typedef struct {
    wt_fun f;
    const double **arg;
    double **res;
    wt_int *iw;
    double *w;
} wt_call;

static int wt_init(wt_call *c, wt_fun f, wt_work work) {
    wt_int na, nr, ni, nw;
    if (work(&na, &nr, &ni, &nw)) return 1;
    c->arg = calloc((size_t)(na > 8 ? na : 8), sizeof(double *));
    c->res = calloc((size_t)(nr > 8 ? nr : 8), sizeof(double *));
    c->iw = calloc((size_t)(ni > 1 ? ni : 1), sizeof(wt_int));
    c->w = calloc((size_t)(nw > 1 ? nw : 1), sizeof(double));
    if (!c->arg || !c->res || !c->iw || !c->w) return 1;
    c->f = f;
    return 0;
}

static void wt_release(wt_call *c) {
    free(c->arg);
    free(c->res);
    free(c->iw);
    free(c->w);
}

#ifdef WT_FIXED
extern int WT_FN(step)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(step)(wt_int *, wt_int *, wt_int *, wt_int *);
extern int WT_FN(probe)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(probe)(wt_int *, wt_int *, wt_int *, wt_int *);
#endif

#ifdef WT_HELD
extern int WT_FN(ctrl)(const double **, double **, wt_int *, double *, int);
extern int WT_WORK(ctrl)(wt_int *, wt_int *, wt_int *, wt_int *);
#endif

/* a caller's workspace: the kernels' argument, result and work buffers
 * (the 'held' variant's also the sampled controller's, ctrl) */
typedef struct {
    wt_call dp, fq, eval;
#ifdef WT_HELD
    wt_call ctrl;
#endif
#ifdef WT_FIXED
    wt_call step, probe;
    double prev[NZ]; /* fixed steps: the last step's start state (io->has_prev) */
#endif
} wt_ws;

/* Shampine's dense output of DOPRI5 (the P matrix of scipy's RK45, rows
 * k1..k7, columns theta^1..theta^4) */
static const double P_DENSE[NSTAGE][4] = {
    {1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0, -12715105075.0 / 11282082432.0},
    {0.0, 0.0, 0.0, 0.0},
    {0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0, 87487479700.0 / 32700410799.0},
    {0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0, -10690763975.0 / 1880347072.0},
    {0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0, 701980252875.0 / 199316789632.0},
    {0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0, -1453857185.0 / 822651844.0},
    {0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0},
};

/* z(t0 + tau) on the dense output of the step z0 -> (h, stages K (NZ x NSTAGE, column-major)) */
static void dense(const double *z0, const double *K, double h, double tau, double *out) {
    double th = tau / h, b[NSTAGE];
    int j, i;
    for (j = 0; j < NSTAGE; j++)
        b[j] = h * th * (P_DENSE[j][0] + th * (P_DENSE[j][1] + th * (P_DENSE[j][2] + th * P_DENSE[j][3])));
    for (i = 0; i < NZ; i++) {
        double s = z0[i];
        for (j = 0; j < NSTAGE; j++) s += b[j] * K[j * NZ + i];
        out[i] = s;
    }
}

static int eval_at(wt_ws *ws, const double *x, const double *p, double *xdot, double *g, double *aux) {
    wt_call *c = &ws->eval;
    c->arg[0] = x;
    c->arg[1] = p;
    c->res[0] = xdot;
    c->res[1] = g;
    c->res[2] = aux;
    return c->f(c->arg, c->res, c->iw, c->w, 0);
}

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

/* the Dormand-Prince step's continuation: its dense output, and the guards there */
typedef struct {
    wt_ws *ws;
    const double *z, *K, *p;
    double h;
} wt_dense_step;

static int dense_advance(void *ctx, double tau, double *zt, double *g) {
    wt_dense_step *d = ctx;
    double xdot[NX], aux[NAUX];
    dense(d->z, d->K, d->h, tau, zt);
    return eval_at(d->ws, zt, d->p, xdot, g, aux);
}

#define WT_DRIVE WT_FN(drive)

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

/* ws: a workspace of wt_ws_new (one call at a time uses it); io in/out; z
 * (NZ) and kz (NZ, dz/dt at z) in/out; p (NP): kernel parameters; thr (NG): guard thresholds; armed (NG, 0/1) in/out; T (nmax),
 * Z (nmax x NZ), AUXS (nmax x NAUX): samples (the step ends; with
 * record_start also z itself first); ev (NZ + NG + NAUX): the event's state,
 * guards and aux (code 1). Returns the code of the header comment, -1 if a
 * kernel failed, -2 for fixed steps in a library without them. */
int WT_DRIVE(wt_ws *ws, wt_io *io, double *z, double *kz, const double *p, const double *thr, double *armed, double *T,
             double *Z, double *AUXS, double *ev) {
    const int ng = NG, naux = NAUX, nmax = io->nmax, act = io->act;
    const double rtol = io->rtol, atol = io->atol, hmax = io->hmax, hmin = io->hmin;
    const double vmax = io->vmax, t_stop = io->t_stop, wtol = io->wtol, atol_rate = io->atol_rate;
    double t = io->t, h = io->h;
    wt_call *c_dp = &ws->dp, *c_fq = &ws->fq;
    double zn[NZ], ze[NZ], kn[NZ], K[NZ * NSTAGE], xdot[NX];
    double g[NG], gn[NG], auxn[NAUX];
    int n = 0, code = 0, accepted = 0, rejected = 0, evals = 0, i;
    double hh, facmax = 10.0;
    if (io->dt > 0.0) {
#ifdef WT_FIXED
        return drive_fixed(ws, io, z, p, thr, armed, T, Z, AUXS, ev);
#else
        return -2; /* a library without the fixed-step kernels (one specialized to a mode) */
#endif
    }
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
        c_dp->arg[0] = z;
        c_dp->arg[1] = kz;
        c_dp->arg[2] = p;
        c_dp->arg[3] = &hh;
        c_dp->res[0] = zn;
        c_dp->res[1] = ze;
        c_dp->res[2] = kn;
        c_dp->res[3] = K;
        c_dp->res[4] = gn;
        c_dp->res[5] = auxn;
        if (c_dp->f(c_dp->arg, c_dp->res, c_dp->iw, c_dp->w, 0)) { code = -1; break; }
        evals += NSTAGE - 1;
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
            fac = err == err ? 0.9 * pow(err, -0.2) : 0.2;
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
            if (locate(dense_advance, &d, hh, z, zn, gn, gn, thr, armed, act, ev, &fired, &tau, &evals)) {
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
        /* the next step (Hairer's controller; the step cut at a stop time keeps h) */
        fac = err > 0 ? 0.9 * pow(err, -0.2) : facmax;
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

#ifdef WT_HELD
/* The sampled controller (a robot profile's sampling and sensors; the 'held'
 * variant, walktune.sim.sampled): the plant's flow is driven by the held
 * torques u_hold of p (a zero-order hold); at each sample instant t_k = k T
 * the controller senses the state (the joint encoders' relative angles,
 * quantised, with noise; the IMU's torso angle and rate with noise; the
 * joint rates with noise; the contact switches: a point is on the ground
 * while held or within contact_gap of it, or when it arrived since the last
 * sample (a latched switch), a knee at its stop alike with knee_gap) and
 * computes u of eq. (15) there (wt_ctrl_held); the torques reach the joints
 * at t_k + delay (a FIFO). Before the first delayed torques arrive, the
 * initial state's torques are held (the robot held still before the start).
 * The Gaussian noise comes from splitmix64 seeded by the caller, its state
 * kept in samp: the same seed gives the same rollout bit for bit. The loop
 * over the samples runs here, calling WT_DRIVE between sample instants;
 * an event (code 1), a full buffer (2) or a failure returns to the caller,
 * which calls again with samp as it was left. */
#include <stdint.h>

/* samp layout: walktune.sim.sampled.SAMP (by index) */
enum { S_PERIOD, S_DELAY, S_K, S_STARTED, S_HEAD, S_COUNT, S_CAP, S_RNG, S_ENC, S_ANG, S_RATE, S_IMU_ANG,
       S_IMU_RATE, S_UHOLD, S_ACT, S_NP, S_SENSED, S_GAP, S_CONTACT_GAP, S_KNEE_GAP, S_NAUX, S_NG, S_LATCH,
       S_MIN_FORCE, S_RELEASE_RATE, S_FIFO };
#define FIFO_W 7

static uint64_t wt_splitmix(uint64_t *s) {
    uint64_t r = (*s += 0x9E3779B97F4A7C15ull);
    r = (r ^ (r >> 30)) * 0xBF58476D1CE4E5B9ull;
    r = (r ^ (r >> 27)) * 0x94D049BB133111EBull;
    return r ^ (r >> 31);
}

static double wt_gauss(uint64_t *s) { /* Box-Muller, one normal from two uniforms in (0, 1) */
    double u1 = ((double)(wt_splitmix(s) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    double u2 = ((double)(wt_splitmix(s) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

static double wt_noisy(double v, double sigma, uint64_t *s) { return sigma > 0.0 ? v + sigma * wt_gauss(s) : v; }

/* Eq. (13) with a ground that cannot pull, solved at each sample: the
 * torques u minimize eq. (14)'s 1/2 u^T H u - r^T u (whose minimizer is
 * eq. (15)'s u0) subject to lam(u) = lam0 + L u >= 0 on the watched rows
 * (the sensed contact points and unlocked knee stops: a ground, or a stop,
 * that cannot pull). H is SPD, so the QP is strictly convex and its KKT
 * point is unique: H u - r = L_Z^T nu, L_Z u = -lam0_Z, nu >= 0 on a
 * binding set Z, lam >= 0 off it. The binding set is found by enumerating
 * the subsets of the watched rows, smallest first (Z empty: u = u0, the
 * paper's eq. (15)): a few 6 x 6 solves, the KKT conditions themselves, not
 * an iterative optimizer. H and L are dense column-major (CasADi's
 * densify). Returns the binding set Z (bit mask), or -1 if none is feasible
 * (u is then u0). lam0 and L are the plant's, at the sensed state. fmin (N): the least normal force
 * asked of a sensed foot point (the stops' least is 0): a point held at exactly zero force lifts off
 * (or strikes) at the first drift of the held torques (walktune.sim.sampled.MIN_FORCE). */
#define WT_QP_TOL 1e-9
static int wt_chol(double *a, int n) { /* in place: the lower factor of the SPD n x n a (row-major); 1 if not SPD */
    int i, j, k;
    for (j = 0; j < n; j++) {
        double d = a[j * n + j];
        for (k = 0; k < j; k++) d -= a[j * n + k] * a[j * n + k];
        if (!(d > 1e-300)) return 1;
        a[j * n + j] = sqrt(d);
        for (i = j + 1; i < n; i++) {
            double v = a[i * n + j];
            for (k = 0; k < j; k++) v -= a[i * n + k] * a[j * n + k];
            a[i * n + j] = v / a[j * n + j];
        }
    }
    return 0;
}

static void wt_chol_solve(const double *l, int n, double *b) { /* b := (l l^T)^-1 b */
    int i, k;
    for (i = 0; i < n; i++) {
        for (k = 0; k < i; k++) b[i] -= l[i * n + k] * b[k];
        b[i] /= l[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) {
        for (k = i + 1; k < n; k++) b[i] -= l[k * n + i] * b[k];
        b[i] /= l[i * n + i];
    }
}

static int wt_qp13(const double *u0, const double *H, const double *r, const double *lam0, const double *L,
                   int watch, double fmin, double *u) {
    double hc[36], hr[6], hl[6][6], scale = 1.0, lam0_s[6];
    int rows[6], m = 0, i, j, k, z;
    for (i = 0; i < 6; i++) {
        if ((watch >> i) & 1) rows[m++] = i;
        if (fabs(lam0[i]) > scale) scale = fabs(lam0[i]);
        lam0_s[i] = lam0[i] - (i < 4 ? fmin : 0.0);  /* lam >= lo as lam - lo >= 0 */
    }
    lam0 = lam0_s;
    memcpy(u, u0, 6 * sizeof(double));
    for (i = 0; i < m; i++) {  /* Z empty: eq. (15) */
        double f = lam0[rows[i]];
        for (k = 0; k < 6; k++) f += L[rows[i] + 6 * k] * u0[k];
        if (f < -WT_QP_TOL * scale) break;
    }
    if (i == m) return 0;
    for (i = 0; i < 6; i++)
        for (j = 0; j < 6; j++) hc[i * 6 + j] = H[i + 6 * j];
    if (wt_chol(hc, 6)) return -1;
    memcpy(hr, r, sizeof hr);
    wt_chol_solve(hc, 6, hr);
    for (i = 0; i < m; i++) {  /* H^-1 L_i^T */
        for (k = 0; k < 6; k++) hl[i][k] = L[rows[i] + 6 * k];
        wt_chol_solve(hc, 6, hl[i]);
    }
    for (k = 1; k <= m; k++)
        for (z = 1; z < (1 << m); z++) {
            double s[36], nu[6], v[6];
            int zi[6], nz = 0, a, b, ok = 1;
            for (i = 0; i < m; i++)
                if ((z >> i) & 1) zi[nz++] = i;
            if (nz != k) continue;
            for (a = 0; a < nz; a++) {  /* the Schur complement L_Z H^-1 L_Z^T nu = -lam0_Z - L_Z H^-1 r */
                const int ra = rows[zi[a]];
                nu[a] = -lam0[ra];
                for (j = 0; j < 6; j++) nu[a] -= L[ra + 6 * j] * hr[j];
                for (b = 0; b < nz; b++) {
                    double sab = 0.0;
                    for (j = 0; j < 6; j++) sab += L[ra + 6 * j] * hl[zi[b]][j];
                    s[a * nz + b] = sab;
                }
            }
            if (wt_chol(s, nz)) continue;  /* dependent rows: another subset holds them */
            wt_chol_solve(s, nz, nu);
            for (a = 0; a < nz; a++)
                if (nu[a] < -WT_QP_TOL * scale) ok = 0;
            if (!ok) continue;
            for (j = 0; j < 6; j++) {
                v[j] = hr[j];
                for (a = 0; a < nz; a++) v[j] += hl[zi[a]][j] * nu[a];
            }
            for (i = 0; i < m && ok; i++) {
                double f;
                if ((z >> i) & 1) continue;
                f = lam0[rows[i]];
                for (j = 0; j < 6; j++) f += L[rows[i] + 6 * j] * v[j];
                if (f < -WT_QP_TOL * scale) ok = 0;
            }
            if (!ok) continue;
            memcpy(u, v, sizeof v);
            for (a = 0, b = 0; a < nz; a++) b |= 1 << rows[zi[a]];
            return b;
        }
    return -1;
}

/* the controller's kernel (eq. (15) and the terms of eq. (13)) at the sensed xs for the contact set act */
typedef struct {
    double u[6], H[36], r[6], lam0[6], L[36], watch[6];
} wt_terms;

static int wt_ctrl_terms(wt_ws *ws, const double *xs, double *pc, int a0, int act, wt_terms *t) {
    int i;
    for (i = 0; i < 6; i++) pc[a0 + i] = (act >> i) & 1;
    ws->ctrl.arg[0] = xs;
    ws->ctrl.arg[1] = pc;
    ws->ctrl.res[0] = t->u;
    ws->ctrl.res[1] = t->H;
    ws->ctrl.res[2] = t->r;
    ws->ctrl.res[3] = t->lam0;
    ws->ctrl.res[4] = t->L;
    ws->ctrl.res[5] = t->watch;
    return ws->ctrl.f(ws->ctrl.arg, ws->ctrl.res, ws->ctrl.iw, ws->ctrl.w, 0);
}

/* u (6) of the controller at the sensed z (model.md's q = x, y, th, th1..th6): the QP of eq. (13) over
 * the sensed contact set, with the release of a contact it holds at zero force where the controller of
 * the leg states without it (eq. (15)) would need the ground to pull there (walktune.sim.modes' rule) */
static int wt_sense(wt_ws *ws, double *samp, const double *z, const double *p, int act, double *u) {
    const double half_pi = 1.5707963267948966, enc = samp[S_ENC];
    const int np = (int)samp[S_NP], a0 = (int)samp[S_ACT];
    double xs[NX], *pc;
    uint64_t s;
    int leg, j, i, it, code = 0;
    memcpy(&s, samp + S_RNG, sizeof s);
    memcpy(xs, z, sizeof xs);
    xs[2] = wt_noisy(z[2], samp[S_IMU_ANG], &s);           /* IMU: torso angle */
    xs[11] = wt_noisy(z[11], samp[S_IMU_RATE], &s);        /* and rate */
    for (leg = 0; leg < 2; leg++) {
        const int o = 3 + 3 * leg;
        double rel[3], rate[3];
        rel[0] = z[o] - z[2];
        rel[1] = z[o + 1] - z[o];
        rel[2] = z[o + 2] - z[o + 1] + half_pi;
        rate[0] = z[9 + o] - z[11];
        rate[1] = z[9 + o + 1] - z[9 + o];
        rate[2] = z[9 + o + 2] - z[9 + o + 1];
        for (j = 0; j < 3; j++) {
            if (enc > 0.0) rel[j] = enc * nearbyint(rel[j] / enc);  /* the encoder's quantisation */
            rel[j] = wt_noisy(rel[j], samp[S_ANG], &s);
            rate[j] = wt_noisy(rate[j], samp[S_RATE], &s);
        }
        xs[o] = xs[2] + rel[0];
        xs[o + 1] = xs[o] + rel[1];
        xs[o + 2] = xs[o + 1] + rel[2] - half_pi;
        xs[9 + o] = xs[11] + rate[0];
        xs[9 + o + 1] = xs[9 + o] + rate[1];
        xs[9 + o + 2] = xs[9 + o + 1] + rate[2];
    }
    memcpy(samp + S_RNG, &s, sizeof s);
    {   /* the contact switches: on while held, when arrived since the last sample (latched), or while a
         * switch that was on stays within its gap of the surface (hysteresis: on at touchdown, off
         * above the gap; the plant's gaps at z) */
        const int naux = (int)samp[S_NAUX], ng = (int)samp[S_NG], g0 = (int)samp[S_GAP];
        const int prev = (int)samp[S_SENSED];
        if (prev & ~act) {  /* a switch that was on, and the plant does not hold it: its gap */
            double *buf = malloc(sizeof(double) * (size_t)(NX + ng + naux));
            if (!buf) return 1;
            if (eval_at(ws, z, p, buf, buf + NX, buf + NX + ng)) { free(buf); return 1; }
            for (i = 0; i < 6; i++)
                if (((prev & ~act) >> i) & 1 && buf[NX + ng + g0 + i] <= samp[i < 4 ? S_CONTACT_GAP : S_KNEE_GAP]
                    && buf[NX + ng + g0 + 6 + i] <= samp[S_RELEASE_RATE])
                    act |= 1 << i;
            free(buf);
        }
        act |= (int)samp[S_LATCH];  /* a switch latches an arrival since the last sample (set by the caller) */
        samp[S_LATCH] = 0.0;
    }
    pc = malloc(sizeof(double) * (size_t)np);
    if (!pc) return 1;
    memcpy(pc, p, sizeof(double) * (size_t)np);
    for (it = 0; it < 7; it++) {  /* each pass releases one or more of the six, or ends */
        wt_terms t, tj;
        int watch = 0, zset, rel = 0;
        if ((code = wt_ctrl_terms(ws, xs, pc, a0, act, &t))) break;
        for (i = 0; i < 6; i++)
            if (t.watch[i] != 0.0) watch |= 1 << i;
        zset = wt_qp13(t.u, t.H, t.r, t.lam0, t.L, watch, samp[S_MIN_FORCE], u);
        if (zset <= 0) break;
        for (j = 0; j < 6; j++) {  /* release test of each contact held at zero force */
            double f;
            if (!((zset >> j) & 1)) continue;
            if ((code = wt_ctrl_terms(ws, xs, pc, a0, act & ~(1 << j), &tj))) break;
            f = t.lam0[j];
            for (i = 0; i < 6; i++) f += t.L[j + 6 * i] * tj.u[i];
            if (f < 0.0) rel |= 1 << j;
        }
        if (code || !rel) break;
        act &= ~rel;
    }
    samp[S_SENSED] = act;
    free(pc);
    return code;
}

/* the sensed torques u reach the joints at t_apply: into the FIFO, or at once */
static int wt_push(double *samp, double t_apply, const double *u) {
    const int cap = (int)samp[S_CAP];
    int tail;
    if ((int)samp[S_COUNT] >= cap) return 1;
    tail = ((int)samp[S_HEAD] + (int)samp[S_COUNT]) % cap;
    samp[S_FIFO + FIFO_W * tail] = t_apply;
    memcpy(samp + S_FIFO + FIFO_W * tail + 1, u, 6 * sizeof(double));
    samp[S_COUNT] += 1;
    return 0;
}

/* As WT_DRIVE (its arguments, io's t_stop the end of this call), with the
 * sampled controller's state samp (walktune.sim.sampled.SAMP); p's u_hold
 * entries are written here. */
int WT_CAT(wt_drive_sampled_, WT_V)(wt_ws *ws, wt_io *io, double *z, double *kz, double *p, const double *thr,
                                    double *armed, double *T, double *Z, double *AUXS, double *ev, double *samp) {
    const int naux = NAUX, nmax = io->nmax, act = io->act, uh = (int)samp[S_UHOLD];
    const double t_end = io->t_stop, period = samp[S_PERIOD], delay = samp[S_DELAY];
    const int cap = (int)samp[S_CAP];
    int ntot = 0, code = 0;
    double u[6];
    if (samp[S_STARTED] == 0.0) {  /* the first sample, at t = 0: its torques are held from the start */
        if (wt_sense(ws, samp, z, p, act, u)) return -1;
        memcpy(p + uh, u, sizeof u);
        if (delay > 0.0 && wt_push(samp, delay, u)) return -1;
        samp[S_STARTED] = 1.0;
        samp[S_K] = 1.0;
        io->fresh = 1;
    }
    for (;;) {
        double t, t_sense = samp[S_K] * period, t_next = t_sense;
        int changed = 0;
        if (samp[S_COUNT] > 0 && samp[S_FIFO + FIFO_W * (int)samp[S_HEAD]] < t_next)
            t_next = samp[S_FIFO + FIFO_W * (int)samp[S_HEAD]];
        if (t_end < t_next) t_next = t_end;
        io->t_stop = t_next;
        io->nmax = nmax - ntot;
        code = WT_DRIVE(ws, io, z, kz, p, thr, armed, T + ntot, Z + (size_t)ntot * NZ, AUXS + (size_t)ntot * naux, ev);
        ntot += io->n;
        io->fresh = 0;
        io->record_start = 0;
        if (code != 0) break;
        t = io->t;
        if (t >= t_end) break;
        if (t >= t_sense - 1e-12) {  /* a sample instant: sense, compute, into the pipeline */
            if (wt_sense(ws, samp, z, p, act, u)) { code = -1; break; }
            if (delay > 0.0) {
                if (wt_push(samp, t_sense + delay, u)) { code = -1; break; }
            } else {
                memcpy(p + uh, u, sizeof u);
                changed = 1;
            }
            samp[S_K] += 1.0;
        }
        while (samp[S_COUNT] > 0 && samp[S_FIFO + FIFO_W * (int)samp[S_HEAD]] <= t + 1e-12) {  /* torques arrive */
            memcpy(p + uh, samp + S_FIFO + FIFO_W * (int)samp[S_HEAD] + 1, sizeof u);
            samp[S_HEAD] = (double)(((int)samp[S_HEAD] + 1) % cap);
            samp[S_COUNT] -= 1;
            changed = 1;
        }
        if (changed) io->fresh = 1;  /* p changed: dz/dt at z again */
    }
    io->n = ntot;
    io->t_stop = t_end;
    return code;
}
#endif
