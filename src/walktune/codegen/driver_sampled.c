/* driver_sampled.c: the sampled controller of driver.c (the 'held' variant,
 * compiled with WT_HELD; included by driver.c, not compiled alone): the
 * sensors' model (encoder quantisation, noise from splitmix64), the
 * contact switches, the torques u of eq. (15) at each sample instant with
 * the ground that cannot pull of eq. (13) (the QP of eq. (14)'s cost,
 * wt_qp13: its KKT point by enumerating binding sets), the delay FIFO, and
 * the loop over the samples (wt_drive_sampled_WT_V) stepping the held
 * flow between sample instants (driver_hold.c: Bogacki-Shampine steps).
 */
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
 * over the samples runs here, stepping the held flow between sample
 * instants (hold_drive, driver_hold.c);
 * an event (code 1), a full buffer (2) or a failure returns to the caller,
 * which calls again with samp as it was left. A contact trigger
 * (S_TRIGGER >= 0 s, the profile's sampling.contact_trigger): when a call
 * starts after a contact event (the plant's held set differs from the last
 * call's, or a switch latched an arrival) an extra sample is taken
 * S_TRIGGER after it (at once for 0, at the state after the reset), the
 * periodic samples keeping their clock. */
#include <stdint.h>

#include "driver_hold.c" /* the held flow between the samples: Bogacki-Shampine steps */

/* samp layout: walktune.sim.sampled.SAMP (by index) */
enum { S_PERIOD, S_DELAY, S_K, S_STARTED, S_HEAD, S_COUNT, S_CAP, S_RNG, S_ENC, S_ANG, S_RATE, S_IMU_ANG,
       S_IMU_RATE, S_UHOLD, S_ACT, S_NP, S_SENSED, S_GAP, S_CONTACT_GAP, S_KNEE_GAP, S_NAUX, S_NG, S_LATCH,
       S_MIN_FORCE, S_RELEASE_RATE, S_TRIGGER, S_T_TRIG, S_LAST_ACT, S_TRIG_ROOM, S_HOLD_TOL, S_FIFO };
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
static int wt_sense(wt_ws *ws, double *samp, const double *z, double *p, int act, double *u) {
    const double half_pi = 1.5707963267948966, enc = samp[S_ENC];
    const int a0 = (int)samp[S_ACT];
    double xs[NX], flags[6];
    uint64_t s;
    wt_terms t, tj, next;  /* a pass's terms, a release test's, and the terms kept for the next pass */
    int leg, j, i, it, have, code = 0;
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
    /* the kernels read the sensed set from p's act flags: written into p for these calls, p's own put back
     * after them (no copy of p per sample) */
    memcpy(flags, p + a0, sizeof flags);
    for (it = 0, have = -1; it < 7; it++) {  /* each pass releases one or more of the six, or ends */
        int watch = 0, zset, rel = 0;
        if (have == act) {  /* the last pass released one contact: its release test computed this set's terms */
            t = next;
        } else if ((code = wt_ctrl_terms(ws, xs, p, a0, act, &t))) {
            break;
        }
        have = -1;
        for (i = 0; i < 6; i++)
            if (t.watch[i] != 0.0) watch |= 1 << i;
        zset = wt_qp13(t.u, t.H, t.r, t.lam0, t.L, watch, samp[S_MIN_FORCE], u);
        if (zset <= 0) break;
        for (j = 0; j < 6; j++) {  /* release test of each contact held at zero force */
            double f;
            if (!((zset >> j) & 1)) continue;
            if ((code = wt_ctrl_terms(ws, xs, p, a0, act & ~(1 << j), &tj))) break;
            f = t.lam0[j];
            for (i = 0; i < 6; i++) f += t.L[j + 6 * i] * tj.u[i];
            if (f < 0.0) {
                if (!rel) {  /* kept: the next pass's terms if this is the only contact released */
                    next = tj;
                    have = act & ~(1 << j);
                }
                rel |= 1 << j;
            }
        }
        if (code || !rel) break;
        act &= ~rel;
    }
    samp[S_SENSED] = act;
    memcpy(p + a0, flags, sizeof flags);
    return code;
}

/* a triggered sample's torques into the FIFO, while fewer than S_TRIG_ROOM are in flight (the periodic
 * samples' own room, cap - S_TRIG_ROOM, stays free for them); else the triggered sample is dropped */
static int wt_push_triggered(double *samp, double t_apply, const double *u);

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

static int wt_push_triggered(double *samp, double t_apply, const double *u) {
    return samp[S_COUNT] < samp[S_TRIG_ROOM] ? wt_push(samp, t_apply, u) : 0;
}

/* the loop over the samples of wt_drive_sampled_WT_V; c_bs: the held flow's step kernel (hold_drive) */
static int sampled_loop(wt_ws *ws, wt_call *c_bs, wt_io *io, double *z, double *kz, double *p, const double *thr,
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
        samp[S_LAST_ACT] = act;
        io->fresh = 1;
    }
    /* a contact event since the last call (the plant's held set changed, or a switch latched an
     * arrival): the contact interrupt schedules a sample S_TRIGGER s after it (S_TRIGGER < 0: none) */
    if (samp[S_TRIGGER] >= 0.0 && ((int)samp[S_LAST_ACT] != act || samp[S_LATCH] != 0.0)) {
        samp[S_T_TRIG] = io->t + samp[S_TRIGGER];
        if (samp[S_TRIGGER] == 0.0) {  /* at once: the torques of the state after the reset */
            if (wt_sense(ws, samp, z, p, act, u)) return -1;
            if (delay > 0.0) {
                if (wt_push_triggered(samp, io->t + delay, u)) return -1;
            } else {
                memcpy(p + uh, u, sizeof u);
            }
            samp[S_T_TRIG] = -1.0;
            io->fresh = 1;
        }
    }
    samp[S_LAST_ACT] = act;
    for (;;) {
        double t, t_sense = samp[S_K] * period, t_next = t_sense, t_trig = samp[S_T_TRIG];
        int changed = 0;
        if (t_trig >= 0.0 && t_trig < t_next) t_next = t_trig;
        if (samp[S_COUNT] > 0 && samp[S_FIFO + FIFO_W * (int)samp[S_HEAD]] < t_next)
            t_next = samp[S_FIFO + FIFO_W * (int)samp[S_HEAD]];
        if (t_end < t_next) t_next = t_end;
        io->t_stop = t_next;
        io->nmax = nmax - ntot;
        code = hold_drive(ws, c_bs, samp[S_HOLD_TOL], io, z, kz, p, thr, armed, T + ntot, Z + (size_t)ntot * NZ,
                          AUXS + (size_t)ntot * naux, ev);
        ntot += io->n;
        io->fresh = 0;
        io->record_start = 0;
        if (code != 0) break;
        t = io->t;
        if (t >= t_end) break;
        if (t >= t_sense - 1e-12 || (t_trig >= 0.0 && t >= t_trig - 1e-12)) {
            /* a sample instant (periodic, or triggered by a contact event): sense, compute, into the pipeline */
            const int periodic = t >= t_sense - 1e-12;
            if (wt_sense(ws, samp, z, p, act, u)) { code = -1; break; }
            if (delay > 0.0) {
                if (periodic ? wt_push(samp, t_sense + delay, u) : wt_push_triggered(samp, t_trig + delay, u)) {
                    code = -1;
                    break;
                }
            } else {
                memcpy(p + uh, u, sizeof u);
                changed = 1;
            }
            if (periodic) samp[S_K] += 1.0;
            if (t_trig >= 0.0 && t >= t_trig - 1e-12) samp[S_T_TRIG] = -1.0;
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

/* As WT_DRIVE (its arguments, io's t_stop the end of this call), with the
 * sampled controller's state samp (walktune.sim.sampled.SAMP); p's u_hold
 * entries are written here (and its act flags during a sample's kernel calls, put back after them). The
 * held flow's step kernel's buffers are this call's own. */
#define WT_DRIVE_SAMPLED WT_FN(drive_sampled)
int WT_DRIVE_SAMPLED(wt_ws *ws, wt_io *io, double *z, double *kz, double *p, const double *thr,
                     double *armed, double *T, double *Z, double *AUXS, double *ev, double *samp) {
    wt_call c_bs = {0};
    int code;
    if (wt_init(&c_bs, WT_FN(bs), WT_WORK(bs))) {
        wt_release(&c_bs);
        return -1;
    }
    code = sampled_loop(ws, &c_bs, io, z, kz, p, thr, armed, T, Z, AUXS, ev, samp);
    wt_release(&c_bs);
    return code;
}
#endif
