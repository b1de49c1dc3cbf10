/* driver_core.h: what every piece of the driver shares (included first by
 * driver.c, not compiled alone): the kernels' declarations (wt_dp, wt_fq,
 * wt_eval of the variant WT_V; wt_step, wt_probe with WT_FIXED; wt_ctrl with
 * WT_HELD), the sizes of wt_driver_io.h, a kernel call's buffers (wt_call),
 * a caller's workspace (wt_ws), Shampine's dense output of the
 * Dormand-Prince pair and one flow evaluation (eval_at). */
#ifndef WT_DRIVER_CORE_H
#define WT_DRIVER_CORE_H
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
#endif
