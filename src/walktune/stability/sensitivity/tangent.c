/* walktune's tangent loops: the exact derivative of the simulator's RK4
 * steps, propagated in C (hand-written; compiled once per machine and
 * kernel variant with the generated lane function of
 * walktune/stability/sensitivity/plant.py, see walktune.stability.sensitivity.lanes).
 *
 * The generated function (defined before this file is included)
 *   static void wts_point(const double **arg, double **res)
 * evaluates, at a state x (WTS_NX) and parameter vector p (WTS_NP), for
 * WTS_L tangent directions (v, w) at once (lanes innermost: entry k of lane
 * l at [k * WTS_L + l]):
 *   res[0] f (WTS_NX)       the flow of eq. (7) (eq. (15)'s torques or eq. (16)'s Q_d)
 *   res[1] f_x v + f_p w    (WTS_NX x WTS_L)
 *   res[2] g (WTS_NG)       the guards
 *   res[3] g_x v + g_p w    (WTS_NG x WTS_L)
 *   res[4] the positive joint power, sum of max(u omega, 0) (1)
 *   res[5] its tangent      (WTS_L)
 *
 * wts_replay: V <- d RK4 / dx V + d RK4 / dp W over n steps from the
 *   states X (n x WTS_NX, row-major) of lengths H (n); the RK4 step is
 *   walktune.codegen.integrator.rk4's, x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4);
 *   with path != NULL also V after every step (n x WTS_NX x WTS_L).
 * wts_point_at: one evaluation of wts_point (all six results).
 * wts_rk4_rate: d/dh of one RK4 step of length h from x0 (WTS_NX).
 * wts_powers: the power and its tangent at n samples X with
 *   the sample tangents VS (n x WTS_NX x WTS_L): pw (n), dpw (n x WTS_L).
 * wts_sizes: WTS_NX, WTS_NP, WTS_NG, WTS_L (the caller checks them).
 * All return 0, or 1 when a result is not finite.
 */
#include <math.h>
#include <string.h>

typedef long long int wts_int;

/* the generated lane function at x for the lanes V, W: f, f_x v + f_p w, g, g_x v + g_p w (the power and its
 * tangent into scratch) */
static void wts_eval(const double *x, const double *p, const double *V, const double *W, double *f, double *dF,
                     double *g, double *dG) {
    const double *arg[4] = {x, p, V, W};
    double pw, dpw[WTS_L];
    double *res[6] = {f, dF, g, dG, &pw, dpw};
    wts_point(arg, res);
}

/* f and f_x v + f_p w at x for the lanes V, W (the guards and their tangents into scratch) */
static void wts_flow(const double *x, const double *p, const double *V, const double *W, double *f, double *dF,
                     double *dG) {
    double g[WTS_NG];
    wts_eval(x, p, V, W, f, dF, g, dG);
}

static int wts_finite(const double *a, wts_int n) {
    wts_int i;
    for (i = 0; i < n; i++)
        if (!isfinite(a[i])) return 0;
    return 1;
}

int wts_replay(const double *X, const double *H, wts_int n, const double *p, double *V, const double *W,
               double *path) {
    enum { NV = WTS_NX * WTS_L };
    double k[4][WTS_NX], K[4][NV], xs[WTS_NX], Vs[NV], dG[WTS_NG * WTS_L];
    wts_int i;
    int j, s;
    for (i = 0; i < n; i++) {
        const double *x = X + i * WTS_NX;
        double h = H[i];
        for (s = 0; s < 4; s++) {
            if (s == 0) {
                wts_flow(x, p, V, W, k[0], K[0], dG);
                continue;
            }
            double c = s == 3 ? h : h / 2;
            for (j = 0; j < WTS_NX; j++) xs[j] = x[j] + c * k[s - 1][j];
            for (j = 0; j < NV; j++) Vs[j] = V[j] + c * K[s - 1][j];
            wts_flow(xs, p, Vs, W, k[s], K[s], dG);
        }
        for (j = 0; j < NV; j++) V[j] = V[j] + h / 6 * (K[0][j] + 2 * K[1][j] + 2 * K[2][j] + K[3][j]);
        if (path) memcpy(path + i * NV, V, sizeof(double) * NV);
    }
    return wts_finite(V, NV) ? 0 : 1;
}

int wts_point_at(const double *x, const double *p, const double *V, const double *W, double *f, double *dF,
                 double *g, double *dG) {
    wts_eval(x, p, V, W, f, dF, g, dG);
    return wts_finite(dF, WTS_NX * WTS_L) && wts_finite(dG, WTS_NG * WTS_L) ? 0 : 1;
}

/* d/dh of x0 + h/6 (k1 + 2 k2 + 2 k3 + k4), by the chain rule through the stages (lane 0) */
int wts_rk4_rate(const double *x0, const double *p, double h, double *out) {
    enum { NV = WTS_NX * WTS_L };
    double V[NV], W[WTS_NP * WTS_L], k1[WTS_NX], k2[WTS_NX], k3[WTS_NX], k4[WTS_NX], xs[WTS_NX];
    double d[NV], d2[WTS_NX], d3[WTS_NX], d4[WTS_NX], dG[WTS_NG * WTS_L];
    int j;
    memset(V, 0, sizeof V);
    memset(W, 0, sizeof W);
    wts_flow(x0, p, V, W, k1, d, dG);
    /* stage 2 at x0 + h/2 k1, its tangent along k1 / 2 */
    for (j = 0; j < WTS_NX; j++) {
        xs[j] = x0[j] + h / 2 * k1[j];
        V[j * WTS_L] = k1[j] / 2;
    }
    wts_flow(xs, p, V, W, k2, d, dG);
    for (j = 0; j < WTS_NX; j++) d2[j] = d[j * WTS_L];
    /* stage 3 at x0 + h/2 k2, along k2 / 2 + h/2 d2 */
    for (j = 0; j < WTS_NX; j++) {
        xs[j] = x0[j] + h / 2 * k2[j];
        V[j * WTS_L] = k2[j] / 2 + h / 2 * d2[j];
    }
    wts_flow(xs, p, V, W, k3, d, dG);
    for (j = 0; j < WTS_NX; j++) d3[j] = d[j * WTS_L];
    /* stage 4 at x0 + h k3, along k3 + h d3 */
    for (j = 0; j < WTS_NX; j++) {
        xs[j] = x0[j] + h * k3[j];
        V[j * WTS_L] = k3[j] + h * d3[j];
    }
    wts_flow(xs, p, V, W, k4, d, dG);
    for (j = 0; j < WTS_NX; j++) d4[j] = d[j * WTS_L];
    for (j = 0; j < WTS_NX; j++)
        out[j] = (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]) / 6 + h / 6 * (2 * d2[j] + 2 * d3[j] + d4[j]);
    return wts_finite(out, WTS_NX) ? 0 : 1;
}

int wts_powers(const double *X, wts_int n, const double *p, const double *VS, const double *W, double *pw,
               double *dpw) {
    enum { NV = WTS_NX * WTS_L };
    const double *arg[4];
    double f[WTS_NX], dF[NV], g[WTS_NG], dG[WTS_NG * WTS_L];
    double *res[6] = {f, dF, g, dG, 0, 0};
    wts_int i;
    arg[1] = p;
    arg[3] = W;
    for (i = 0; i < n; i++) {
        arg[0] = X + i * WTS_NX;
        arg[2] = VS + i * NV;
        res[4] = pw + i;
        res[5] = dpw + i * WTS_L;
        wts_point(arg, res);
    }
    return wts_finite(dpw, n * WTS_L) ? 0 : 1;
}

void wts_sizes(wts_int *out) {
    out[0] = WTS_NX;
    out[1] = WTS_NP;
    out[2] = WTS_NG;
    out[3] = WTS_L;
}
