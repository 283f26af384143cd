/*
 * piezoctl: the piezostage tracking controller, C99 (see piezoctl.h for the equations).
 *
 * The Bouc-Wen functions below are the per-sample arithmetic of piezostage.hysteresis's
 * controller model, integration="exact" (_rate, bw_increment, _exact_branch, _exact_crossing,
 * _exact_increment, _controller_increment, play and _inverse_exact): for n = 1 the exact
 * solution of Eq. (3.3) on each branch (one expm1 per evaluation) and Halley's method on it;
 * else Heun sub-steps in the input variable and Newton.
 */
#include "piezoctl.h"

#include <math.h>

/* ---------------------------------------------------------------- Bouc-Wen ------------ */

typedef struct {
    double d, alpha, beta, gamma, n, du_max, inv_du_max, r;
} bw_t;

/* dh/du on a branch of direction s = sign(du) */
static double bw_rate(const bw_t *b, double h, double s)
{
    double ah = fabs(h);
    double p;
    if (b->n == 1.0) {
        return b->alpha * b->d - b->beta * s * h - b->gamma * ah;
    }
    p = pow(ah, b->n - 1.0);
    return b->alpha * b->d - b->beta * s * p * h - b->gamma * p * ah;
}

/* new h after an input increment du (Heun sub-steps of at most du_max) */
static double bw_increment(const bw_t *b, double h, double du)
{
    double s, k1, k2, step;
    long m, i;
    if (du == 0.0) {
        return h;
    }
    s = du > 0.0 ? 1.0 : -1.0;
    if (fabs(du) <= b->du_max) {
        k1 = bw_rate(b, h, s);
        return h + 0.5 * du * (k1 + bw_rate(b, h + du * k1, s));
    }
    m = (long)ceil(fabs(du) / b->du_max);
    step = du / (double)m;
    for (i = 0; i < m; ++i) {
        k1 = bw_rate(b, h, s);
        k2 = bw_rate(b, h + step * k1, s);
        h = h + 0.5 * step * (k1 + k2);
    }
    return h;
}

/* expm1(x): for |x| <= 0.28 its Taylor series x + x^2 / 2 + x^3 (1/3! + x/4! + ... + x^10/13!)
   (the remainder is below |x|^13/14! = 2e-18 of the result), the tail evaluated by Estrin's
   scheme (a short dependency chain: about 13 ns here against 25-35 ns for libm's) and added
   smallest first; within 0.77 ulp of the exact value (tested against expm1l: 0.76 measured,
   as glibc's expm1); else libm's expm1. The inverse's evaluations on the 1 Hz sine all have
   |x| < 0.26 */
static double bw_expm1(double x)
{
    double x2, x3, x4, x8, q0, q1, q2;
    if (!(fabs(x) <= 0.28)) {
        return expm1(x);
    }
    x2 = x * x;
    x3 = x2 * x;
    x4 = x2 * x2;
    x8 = x4 * x4;
    q0 = (1.0 / 6.0 + x * (1.0 / 24.0)) + x2 * (1.0 / 120.0 + x * (1.0 / 720.0));
    q1 = (1.0 / 5040.0 + x * (1.0 / 40320.0)) + x2 * (1.0 / 362880.0 + x * (1.0 / 3628800.0));
    q2 = (1.0 / 39916800.0 + x * (1.0 / 479001600.0)) + x2 * (1.0 / 6227020800.0);
    return x + (0.5 * x2 + x3 * ((q0 + x4 * q1) + x8 * q2));
}

/* n = 1: on a branch (direction s = sign(du), sign sg of h) Eq. (3.3) is linear in h,
   dh/du = a - c h with a = alpha d and c = beta s + gamma sg, solved exactly:
   h(du) = h + (a / c - h) (1 - exp(-c du)) = h - (k / c) expm1(-c du), k = a - c h
   (h + a du for c = 0); *dh = dh/du at the end = k exp(-c du). inv_c = 1 / c (0 for c = 0),
   computed by the caller off the dependency chain. */
static double bw_branch(double a, double c, double inv_c, double h, double du, double *dh)
{
    double k = a - c * h, em;
    if (c == 0.0) {
        *dh = k;
        return h + k * du;
    }
    em = bw_expm1(-c * du);
    *dh = k * (1.0 + em);
    return h - k * em * inv_c;
}

/* 1 / c, 0 for c = 0 */
static double bw_inv(double c)
{
    return c == 0.0 ? 0.0 : 1.0 / c;
}

/* n = 1: the input move at which h, of sign opposite to s, reaches 0 on its branch (c):
   log1p(-c h / a) / c (-h / a for c = 0), signed like s; HUGE_VAL where h never reaches 0 */
static double bw_crossing(double a, double c, double h)
{
    double x = -c * h / a;
    if (c == 0.0) {
        return -h / a;
    }
    if (!(x > -1.0)) {
        return HUGE_VAL;
    }
    return log1p(x) / c;
}

/* n = 1: h after the input move du from h, exact (the branch, split where h crosses 0) */
static double bw_exact(const bw_t *b, double h, double du)
{
    const double a = b->alpha * b->d;
    const double s = du > 0.0 ? 1.0 : -1.0;
    double dh, x0, c2;
    if (du == 0.0) {
        return h;
    }
    if (s * h < 0.0) {
        double c = b->beta * s + b->gamma * (h > 0.0 ? 1.0 : -1.0);
        double kmax = a - c * h > a ? a - c * h : a;  /* the largest |dh/du| on the way to 0 */
        if (fabs(h) > kmax * fabs(du)) {
            return bw_branch(a, c, bw_inv(c), h, du, &dh);  /* cannot reach 0 */
        }
        x0 = bw_crossing(a, c, h);
        if (s * du <= s * x0) {
            return bw_branch(a, c, bw_inv(c), h, du, &dh);
        }
        du -= x0;
        h = 0.0;
    }
    c2 = (b->beta + b->gamma) * s;
    return bw_branch(a, c2, bw_inv(c2), h, du, &dh);
}

/* play (backlash) operator of half-width r */
static double play_op(double prev, double u, double r)
{
    if (u > prev + r) {
        return u - r;
    }
    if (u < prev - r) {
        return u + r;
    }
    return prev;
}

/* the model state follows the voltage u (see hysteresis_step); for n = 1 exactly (bw_exact),
   else Heun sub-steps (bw_increment) */
static void bw_step(const bw_t *b, double *h, double *q, double u)
{
    double qn = play_op(*q, u, b->r);
    double du = qn - *q;
    *h = b->n == 1.0 ? bw_exact(b, *h, du) : bw_increment(b, *h, du);
    *q = qn;
}

/* the model state follows the voltage u the inverse gave (u_inv, with its h_inv) or, where the
   limiter changed it or h_inv is unknown (NaN), as bw_step */
static void bw_follow(const bw_t *b, double *h, double *q, double u, double u_inv,
                      double h_inv)
{
    if (u == u_inv && h_inv == h_inv) {
        *q = play_op(*q, u, b->r);
        *h = h_inv;
    } else {
        bw_step(b, h, q, u);
    }
}

/* the voltage u with d u - h' = xd, h' the state after u from (h, q); see inverse_voltage.
   *h_after: h' where the solution gives it (to the solver's precision), else NaN */
static double bw_inverse(const bw_t *b, double xd, double h, double q, double u_lo, double u_hi,
                         double *h_after)
{
    const double d = b->d, r = b->r;
    double s, edge, bound, span, e, dq, hb, res, hn, s2, jac, dq_new, tol, slope;
    int it;
    *h_after = h;
    if (xd + h <= d * (q + r) && xd + h >= d * (q - r)) {
        return (xd + h) / d;  /* inside the play band the state holds */
    }
    *h_after = NAN;
    s = xd + h > d * (q + r) ? 1.0 : -1.0;
    edge = q + s * r;
    bound = s > 0.0 ? u_hi : u_lo;
    span = bound - edge;
    if (s * span <= 0.0) {
        return (xd + h) / d;
    }
    e = xd - (d * edge - h);
    tol = 1e-12 * (1.0 + fabs(edge));
    if (b->n == 1.0) {
        /* the exact branch solution (bw_branch): on the branch where the root lies (past the
           crossing of h = 0 if x_h there is still short of the target) solve
           g(t) = d t - (h(t) - hb0) - eb = 0 from the root of a quadratic close to it (below),
           by Halley's method (one expm1 per iteration) */
        const double a = b->alpha * d;
        const double cmax = fabs(b->beta) + fabs(b->gamma);
        double base = 0.0, hb0 = h, eb = e, c, inv_c, k0, qa, qb, disc, t, t_new, g, g1, g2;
        double step, dh, kmax, c3;
        c = b->beta * s + b->gamma * (h > 0.0 ? 1.0 : (h < 0.0 ? -1.0 : s));
        kmax = a - c * h > a ? a - c * h : a;  /* the largest |dh/du| on the way to h = 0 */
        /* the root lies past h = 0 only if x_h there, at least d |h| / kmax - |h| away, is
           short of the target: where |h| (d - kmax) >= kmax |e| it does not */
        if (s * h < 0.0 && fabs(h) * (d - kmax) < kmax * fabs(e)) {
            double x0 = bw_crossing(a, c, h);
            if (s * x0 < s * span && s * (d * x0 + h - e) < 0.0) {
                base = x0;  /* x_h at the crossing is short of the target: past it */
                hb0 = 0.0;
                eb = e - (d * x0 + h);
                c = (b->beta + b->gamma) * s;
            }
        }
        inv_c = bw_inv(c);
        k0 = a - c * hb0;
        qa = 0.5 * c * k0;
        qb = d - k0;
        if (!(qb > 1e-3 * d)) {
            qb = 1e-3 * d;  /* a state outside the loop (a user's h0): as the Newton guard */
        }
        /* the start: g(t) = qb t + (k0 / c) (expm1(-c t) + c t) = eb with
           expm1(-x) + x = x^2 / (2 (1 + x / 3)) + O(x^4) (a Pade form of its Taylor series,
           error x^4 / 72 against the second-order Taylor expansion's x^3 / 6): the quadratic
           (qa + qb c / 3) t^2 + (qb - eb c / 3) t - eb = 0; where |c eb| is not below qb the
           second-order Taylor expansion qa t^2 + qb t - eb = 0 */
        c3 = c * (1.0 / 3.0);
        if (fabs(c * eb) < qb) {
            qa += qb * c3;
            qb -= eb * c3;
        }
        disc = qb * qb + 4.0 * qa * eb;
        t = disc > 0.0 ? 2.0 * eb / (qb + sqrt(disc)) : eb / qb;
        for (it = 0; it < 8; ++it) {
            if (s * (base + t) > s * span) {
                /* past the bound: a voltage past it if the bound does not reach the target,
                   else go on from halfway to it */
                hb = bw_exact(b, h, span);
                res = d * bound - hb - xd;
                if (s * res <= 0.0) {
                    return bound - res / d;
                }
                t = 0.5 * (t + span - base);
            }
            hn = bw_branch(a, c, inv_c, hb0, t, &dh);
            g = d * t - (hn - hb0) - eb;
            g1 = d - dh;
            g2 = c * dh;  /* g'' = -h'' */
            if (g1 < 1e-3 * d) {
                g1 = 1e-3 * d;  /* outside the loop: a damped Newton step */
                g2 = 0.0;
            }
            step = 2.0 * g * g1 / (2.0 * g1 * g1 - g * g2);
            t_new = t - step;
            if (s * t_new < 0.0) {
                t_new = 0.5 * t;
            }
            step = t_new - t;
            t = t_new;
            /* stop when this step is below the tolerance or when the next would be:
               |next| <= (|g''| / g') (|g''| / g' + |c|) |step|^3 bounds Halley's cubic
               convergence constant g''^2 / (4 g'^2) - g''' / (6 g') (|g'''| = |c g''|) */
            if ((fabs(step) <= tol
                 || fabs(g2) * (fabs(g2) + cmax * g1) * fabs(step * step * step)
                        <= 0.1 * tol * g1 * g1)
                && s * (base + t) <= s * span) {
                /* h' from the last evaluation's Taylor expansion: the neglected terms are
                   below the stop's own bound times g' */
                *h_after = hn + step * (dh - 0.5 * step * g2);
                return edge + base + t;
            }
        }
        return edge + base + t;
    }
    slope = d - bw_rate(b, h, s);
    dq = slope > 1e-3 * d ? e / slope : e / d;
    if (s * dq > s * span) {
        hb = bw_increment(b, h, span);
        res = d * bound - hb - xd;
        if (s * res <= 0.0) {  /* the bound does not reach the target: a voltage past it */
            return bound - res / d;
        }
        dq = 0.5 * span;
    }
    for (it = 0; it < 8; ++it) {
        hn = bw_increment(b, h, dq);
        res = d * (edge + dq) - hn - xd;
        s2 = dq >= 0.0 ? 1.0 : -1.0;
        jac = d - bw_rate(b, hn, s2);
        if (jac < 1e-3 * d) {
            jac = 1e-3 * d;
        }
        dq_new = dq - res / jac;
        if (s * dq_new > s * span) {  /* past the bound: as above */
            hb = bw_increment(b, h, span);
            res = d * bound - hb - xd;
            if (s * res <= 0.0) {
                return bound - res / d;
            }
            dq = 0.5 * (dq + span);
            continue;
        }
        if (s * dq_new < 0.0) {
            dq_new = 0.0;
        }
        if (fabs(dq_new - dq) <= tol) {
            return edge + dq_new;
        }
        dq = dq_new;
    }
    return edge + dq;
}

static bw_t bw_of(const piezoctl_params_t *p)
{
    bw_t b;
    b.d = p->bw_d;
    b.alpha = p->bw_alpha;
    b.beta = p->bw_beta;
    b.gamma = p->bw_gamma;
    b.n = p->bw_n;
    b.du_max = p->bw_du_max;
    b.inv_du_max = 1.0 / p->bw_du_max;
    b.r = p->bw_play;
    return b;
}

/* ------------------------------------------------------ Prandtl-Ishlinskii inverse ------ */

/* u = u_offset + sum wp_j F_{rp_j}[z], z = sum ws_i dz(x - x_offset; rs_i); updates plays */
static double pi_inverse(const piezoctl_params_t *p, double *plays, double x)
{
    double z = 0.0, u = p->pi_u_offset, xo, t;
    int i;
    if (p->pi_x_max > p->pi_x_min) {
        x = x < p->pi_x_min ? p->pi_x_min : (x > p->pi_x_max ? p->pi_x_max : x);
    }
    xo = x - p->pi_x_offset;
    for (i = 0; i < p->pi_n_deadzone; ++i) {
        double r = p->pi_deadzone_thresholds[i];
        if (r >= 0.0) {
            t = xo - r > 0.0 ? xo - r : 0.0;
        } else {
            t = xo - r < 0.0 ? xo - r : 0.0;
        }
        z += p->pi_deadzone_weights[i] * t;
    }
    for (i = 0; i < p->pi_n_play; ++i) {
        plays[i] = play_op(plays[i], z, p->pi_play_thresholds[i]);
        u += p->pi_play_weights[i] * plays[i];
    }
    return u;
}

/* -------------------------------------------------------------------- checks ------------ */

static int all_finite(const double *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

/* roots of 1 + a1 z^-1 + ... + a_{n-1} z^-(n-1) strictly inside the unit circle (Schur-Cohn
   step-down: every reflection coefficient below 1 in magnitude) */
static int poly_stable(const double *a, int n)
{
    double w[PIEZOCTL_MAX_ZPETC], t[PIEZOCTL_MAX_ZPETC];
    int m, i;
    if (n < 1 || n > PIEZOCTL_MAX_ZPETC) {
        return 0;
    }
    for (i = 0; i < n; ++i) {
        w[i] = a[i];
    }
    for (m = n - 1; m > 0; --m) {
        double k = w[m] / w[0];
        if (!(fabs(k) < 1.0)) {
            return 0;
        }
        for (i = 0; i < m; ++i) {
            t[i] = (w[i] - k * w[m - i]) / (1.0 - k * k);
        }
        for (i = 0; i < m; ++i) {
            w[i] = t[i];
        }
    }
    return 1;
}

static int shaper_on(const piezoctl_params_t *p) { return p->n_shaper_taps > 0; }
static int zpetc_on(const piezoctl_params_t *p) { return p->n_zpetc_num > 0; }

/* the shaper's advance (its half-length for a zero-phase shaper) plus the ZPETC's preview */
int piezoctl_preview(const piezoctl_params_t *p)
{
    if (p == 0) {
        return -1;
    }
    return (shaper_on(p) ? p->shaper_advance : 0) + (zpetc_on(p) ? p->zpetc_preview : 0);
}

int piezoctl_check(const piezoctl_params_t *p)
{
    const double scalars[] = {
        p ? p->sample_time : 0.0, p ? p->kp : 0.0, p ? p->ki1 : 0.0, p ? p->ki0 : 0.0,
        p ? p->aw_gain : 0.0, p ? p->u_min : 0.0, p ? p->u_max : 0.0,
        p ? p->ff_scale : 0.0, p ? p->ff_offset : 0.0, p ? p->series_gain : 0.0,
        p ? p->bw_d : 0.0, p ? p->bw_alpha : 0.0, p ? p->bw_beta : 0.0, p ? p->bw_gamma : 0.0,
        p ? p->bw_n : 0.0, p ? p->bw_du_max : 0.0, p ? p->bw_play : 0.0, p ? p->bw_h0 : 0.0,
        p ? p->bw_q0 : 0.0, p ? p->pi_u_offset : 0.0, p ? p->pi_x_offset : 0.0,
        p ? p->pi_x_min : 0.0, p ? p->pi_x_max : 0.0};
    int i, preview;
    double sum;
    if (p == 0) {
        return PIEZOCTL_E_NULL;
    }
    if (!all_finite(scalars, (int)(sizeof scalars / sizeof scalars[0]))) {
        return PIEZOCTL_E_NONFINITE;
    }
    if (p->n_notches >= 0 && p->n_notches <= PIEZOCTL_MAX_NOTCHES) {
        for (i = 0; i < p->n_notches; ++i) {
            if (!all_finite(p->notch_b[i], 3) || !all_finite(p->notch_a[i], 2)) {
                return PIEZOCTL_E_NONFINITE;
            }
        }
    }
    if (p->n_shaper_taps > 0 && p->n_shaper_taps <= PIEZOCTL_MAX_SHAPER_TAPS
        && !all_finite(p->shaper_taps, p->n_shaper_taps)) {
        return PIEZOCTL_E_NONFINITE;
    }
    if (p->n_zpetc_num > 0 && p->n_zpetc_num <= PIEZOCTL_MAX_ZPETC
        && p->n_zpetc_den > 0 && p->n_zpetc_den <= PIEZOCTL_MAX_ZPETC
        && (!all_finite(p->zpetc_num, p->n_zpetc_num)
            || !all_finite(p->zpetc_den, p->n_zpetc_den))) {
        return PIEZOCTL_E_NONFINITE;
    }
    if (p->inverse_kind == PIEZOCTL_INV_PRANDTL_ISHLINSKII
        && p->pi_n_play >= 0 && p->pi_n_play <= PIEZOCTL_MAX_PI_TERMS
        && p->pi_n_deadzone >= 0 && p->pi_n_deadzone <= PIEZOCTL_MAX_PI_TERMS
        && (!all_finite(p->pi_play_thresholds, p->pi_n_play)
            || !all_finite(p->pi_play_weights, p->pi_n_play)
            || !all_finite(p->pi_play_initial, p->pi_n_play)
            || !all_finite(p->pi_deadzone_thresholds, p->pi_n_deadzone)
            || !all_finite(p->pi_deadzone_weights, p->pi_n_deadzone))) {
        return PIEZOCTL_E_NONFINITE;
    }
    if (p->n_learned > 0 && p->learned != 0 && !all_finite(p->learned, p->n_learned)) {
        return PIEZOCTL_E_NONFINITE;
    }
    if (!(p->u_min < p->u_max)) {
        return PIEZOCTL_E_LIMITS;
    }
    if (!(p->sample_time > 0.0)) {
        return PIEZOCTL_E_SAMPLE_TIME;
    }
    if (p->kp < 0.0 || p->ki1 < 0.0 || p->ki0 < 0.0) {
        return PIEZOCTL_E_GAIN;
    }
    if (p->anti_windup != PIEZOCTL_AW_NONE && p->anti_windup != PIEZOCTL_AW_BACK_CALCULATION
        && p->anti_windup != PIEZOCTL_AW_CLAMPING) {
        return PIEZOCTL_E_ANTI_WINDUP;
    }
    if (p->anti_windup == PIEZOCTL_AW_BACK_CALCULATION && !(p->aw_gain >= 0.0 && p->aw_gain <= 1.0)) {
        return PIEZOCTL_E_ANTI_WINDUP;
    }
    if (p->n_notches < 0 || p->n_notches > PIEZOCTL_MAX_NOTCHES) {
        return PIEZOCTL_E_NOTCH_COUNT;
    }
    for (i = 0; i < p->n_notches; ++i) {
        double a1 = p->notch_a[i][0], a2 = p->notch_a[i][1];
        if (!(fabs(a2) < 1.0 && fabs(a1) < 1.0 + a2)) {
            return PIEZOCTL_E_NOTCH_UNSTABLE;
        }
    }
    if (p->n_shaper_taps < 0 || p->n_shaper_taps > PIEZOCTL_MAX_SHAPER_TAPS) {
        return PIEZOCTL_E_SHAPER;
    }
    if (shaper_on(p)) {
        if (p->shaper_advance < 0 || p->shaper_advance >= p->n_shaper_taps) {
            return PIEZOCTL_E_SHAPER;
        }
        sum = 0.0;
        for (i = 0; i < p->n_shaper_taps; ++i) {
            sum += p->shaper_taps[i];
        }
        if (!(fabs(sum - 1.0) <= 1e-9)) {  /* unit DC gain: a shaper must not scale */
            return PIEZOCTL_E_SHAPER;
        }
    } else if (p->shaper_advance != 0) {
        return PIEZOCTL_E_SHAPER;
    }
    if (p->n_zpetc_num < 0 || p->n_zpetc_num > PIEZOCTL_MAX_ZPETC) {
        return PIEZOCTL_E_ZPETC;
    }
    if (zpetc_on(p)) {
        if (p->n_zpetc_den < 1 || p->n_zpetc_den > PIEZOCTL_MAX_ZPETC
            || p->zpetc_den[0] != 1.0 || p->zpetc_preview < 0) {
            return PIEZOCTL_E_ZPETC;
        }
        if (!poly_stable(p->zpetc_den, p->n_zpetc_den)) {
            return PIEZOCTL_E_ZPETC_UNSTABLE;
        }
    } else if (p->zpetc_preview != 0) {
        return PIEZOCTL_E_ZPETC;
    }
    preview = piezoctl_preview(p);
    if (preview < 0 || preview > PIEZOCTL_MAX_PREVIEW) {
        return PIEZOCTL_E_PREVIEW;
    }
    if ((p->feedforward != PIEZOCTL_FF_NONE && p->feedforward != PIEZOCTL_FF_PARALLEL
         && p->feedforward != PIEZOCTL_FF_SERIES)
        || (p->inverse_kind != PIEZOCTL_INV_BOUC_WEN
            && p->inverse_kind != PIEZOCTL_INV_PRANDTL_ISHLINSKII)
        || p->series_gain < 0.0) {
        return PIEZOCTL_E_FEEDFORWARD;
    }
    if (p->feedforward != PIEZOCTL_FF_NONE && p->inverse_kind == PIEZOCTL_INV_BOUC_WEN) {
        double hs, slope;
        if (!(p->bw_d > 0.0 && p->bw_alpha > 0.0 && p->bw_beta + p->bw_gamma > 0.0
              && p->bw_n >= 1.0 && p->bw_du_max > 0.0 && p->bw_play >= 0.0)) {
            return PIEZOCTL_E_BOUC_WEN;
        }
        /* physical (invertible) loop: dh/du < d on every reachable rising branch */
        hs = pow(p->bw_alpha * p->bw_d / (p->bw_beta + p->bw_gamma), 1.0 / p->bw_n);
        slope = p->bw_alpha * p->bw_d;
        if (p->bw_alpha * p->bw_d + (p->bw_beta - p->bw_gamma) * pow(hs, p->bw_n) > slope) {
            slope = p->bw_alpha * p->bw_d + (p->bw_beta - p->bw_gamma) * pow(hs, p->bw_n);
        }
        if (!(slope < p->bw_d)) {
            return PIEZOCTL_E_BOUC_WEN;
        }
    }
    if (p->feedforward != PIEZOCTL_FF_NONE && p->inverse_kind == PIEZOCTL_INV_PRANDTL_ISHLINSKII) {
        if (p->pi_n_play < 1 || p->pi_n_play > PIEZOCTL_MAX_PI_TERMS
            || p->pi_n_deadzone < 1 || p->pi_n_deadzone > PIEZOCTL_MAX_PI_TERMS) {
            return PIEZOCTL_E_PRANDTL_ISHLINSKII;
        }
        for (i = 0; i < p->pi_n_play; ++i) {
            if (p->pi_play_thresholds[i] < 0.0) {
                return PIEZOCTL_E_PRANDTL_ISHLINSKII;
            }
        }
        if (p->pi_x_min > p->pi_x_max) {
            return PIEZOCTL_E_LIMITS;
        }
    }
    if (p->n_learned < 0 || (p->n_learned > 0 && p->learned == 0)) {
        return PIEZOCTL_E_LEARNED;
    }
    if (p->p_filter != 0 && p->p_filter != 1) {
        return PIEZOCTL_E_P_FILTER;
    }
    if (p->p_filter) {
        const double *b = p->p_filter_b, *a = p->p_filter_a;
        if (!all_finite(b, 3) || !all_finite(a, 2)) {
            return PIEZOCTL_E_NONFINITE;
        }
        if (!(fabs(a[1]) < 1.0 && fabs(a[0]) < 1.0 + a[1])) {
            return PIEZOCTL_E_P_FILTER;  /* a pole on or outside the unit circle */
        }
        /* unit DC gain: sum b = 1 + a1 + a2 (> 0 for a stable pair) */
        if (!(fabs(b[0] + b[1] + b[2] - (1.0 + a[0] + a[1])) <= 1e-9 * (1.0 + a[0] + a[1]))) {
            return PIEZOCTL_E_P_FILTER;
        }
    }
    return PIEZOCTL_OK;
}

const char *piezoctl_strerror(int code)
{
    static const char *const msg[PIEZOCTL_N_ERRORS] = {
        "success",
        "null pointer (controller or parameters)",
        "a coefficient is NaN or infinite",
        "limits in the wrong order (need u_min < u_max, and pi_x_min <= pi_x_max)",
        "sample time must be > 0",
        "PI gains must be >= 0 (kp, ki1, ki0)",
        "anti_windup must be 0 (none), 1 (back-calculation) or 2 (clamping), and aw_gain in [0, 1]",
        "n_notches must be 0, 1 or 2",
        "unstable notch: need |a2| < 1 and |a1| < 1 + a2",
        "input shaper: n_shaper_taps in [0, PIEZOCTL_MAX_SHAPER_TAPS], 0 <= shaper_advance < "
        "n_shaper_taps, taps summing to 1 (shaper_advance 0 when off)",
        "ZPETC: n_zpetc_num in [0, PIEZOCTL_MAX_ZPETC], n_zpetc_den in [1, PIEZOCTL_MAX_ZPETC], "
        "zpetc_den[0] = 1, zpetc_preview >= 0 (0 when off)",
        "unstable ZPETC denominator (a pole on or outside the unit circle)",
        "preview longer than the buffer (shaper advance + ZPETC preview > PIEZOCTL_MAX_PREVIEW)",
        "feedforward must be 0 (none), 1 (parallel) or 2 (series), inverse_kind 0 (Bouc-Wen) or "
        "1 (Prandtl-Ishlinskii), series_gain >= 0",
        "Bouc-Wen inverse: need d > 0, alpha > 0, beta + gamma > 0, n >= 1, du_max > 0, "
        "play >= 0 and a physical loop (max dh/du < d)",
        "Prandtl-Ishlinskii inverse: 1 to PIEZOCTL_MAX_PI_TERMS play and dead-zone terms, play "
        "thresholds >= 0",
        "learned table: n_learned >= 0 and a table when n_learned > 0",
        "proportional path's low-pass: p_filter 0 or 1, finite coefficients, a stable pair "
        "(|a2| < 1, |a1| < 1 + a2) and unit DC gain",
    };
    if (code < 0 || code >= PIEZOCTL_N_ERRORS) {
        return "unknown piezoctl error code";
    }
    return msg[code];
}

/* -------------------------------------------------------------- init / reset ------------ */

int piezoctl_init(piezoctl_t *c, const piezoctl_params_t *p)
{
    int rc;
    if (c == 0) {
        return PIEZOCTL_E_NULL;
    }
    rc = piezoctl_check(p);
    if (rc != PIEZOCTL_OK) {
        return rc;
    }
    c->p = *p;
    c->preview = piezoctl_preview(p);
    piezoctl_reset(c);
    return PIEZOCTL_OK;
}

void piezoctl_reset(piezoctl_t *c)
{
    const piezoctl_params_t *p = &c->p;
    int i, j;
    c->k = 0;
    c->integ = 0.0;
    c->e_prev = 0.0;
    for (i = 0; i < PIEZOCTL_MAX_NOTCHES; ++i) {
        c->notch_s[i][0] = 0.0;
        c->notch_s[i][1] = 0.0;
    }
    for (i = 0; i <= PIEZOCTL_MAX_PREVIEW; ++i) {
        c->delay[i] = 0.0;
    }
    for (i = 0; i < PIEZOCTL_MAX_SHAPER_TAPS; ++i) {
        c->ring[i] = 0.0;
    }
    c->ring_pos = 0;
    c->delay_pos = 0;
    c->learned_pos = 0;
    for (i = 0; i < PIEZOCTL_MAX_ZPETC; ++i) {
        c->zx[i] = 0.0;
        c->zy[i] = 0.0;
    }
    /* the shaper's non-zero taps, in increasing delay */
    c->n_sparse = 0;
    for (i = 0; i < p->n_shaper_taps; ++i) {
        if (p->shaper_taps[i] != 0.0) {
            c->sparse_idx[c->n_sparse] = i;
            c->sparse_val[c->n_sparse] = p->shaper_taps[i];
            ++c->n_sparse;
        }
    }
    c->h = c->h_prev = p->bw_h0;
    c->q = c->q_prev = p->bw_q0;
    for (j = 0; j < PIEZOCTL_MAX_PI_TERMS; ++j) {
        c->pi_play[j] = c->pi_play_prev[j] = j < p->pi_n_play ? p->pi_play_initial[j] : 0.0;
    }
    c->sig.r = c->sig.r_loop = c->sig.x_ff = c->sig.u_ff = 0.0;
    c->sig.u_unlimited = c->sig.u = 0.0;
    c->pf_s[0] = c->pf_s[1] = 0.0;
}

/* reference history before the first sample: held at the first r_ahead, filters in their
   steady state there */
static void prime(piezoctl_t *c, double r0)
{
    const piezoctl_params_t *p = &c->p;
    double g = 0.0, sn = 0.0, sd = 0.0;
    int i;
    for (i = 0; i <= c->preview; ++i) {
        c->delay[i] = r0;
    }
    for (i = 0; i < p->n_shaper_taps; ++i) {
        c->ring[i] = r0;
    }
    if (zpetc_on(p)) {
        for (i = 0; i < p->n_zpetc_num; ++i) {
            sn += p->zpetc_num[i];
        }
        for (i = 0; i < p->n_zpetc_den; ++i) {
            sd += p->zpetc_den[i];
        }
        g = sn / sd;  /* sd > 0: a stable denominator with den[0] = 1 has a positive sum */
        for (i = 0; i < PIEZOCTL_MAX_ZPETC; ++i) {
            c->zx[i] = r0;
            c->zy[i] = r0 * g;
        }
    }
}

/* --------------------------------------------------------------------- step ------------- */

double piezoctl_step(piezoctl_t *c, double r_ahead, double y)
{
    const piezoctl_params_t *p = &c->p;
    double s, r_loop, e, i_new, u_pi, v, uc, x_ff = 0.0, u_ff = 0.0;
    double h_after = NAN;  /* the Bouc-Wen state after the inverse's voltage */
    int i, j, nxt;
    if (c->k == 0) {
        prime(c, r_ahead);
    }
    /* reference delay line: r[k] is the r_ahead of P samples ago */
    c->delay[c->delay_pos] = r_ahead;
    nxt = c->delay_pos == c->preview ? 0 : c->delay_pos + 1;
    c->sig.r = c->delay[nxt];
    c->delay_pos = nxt;
    /* input shaper (FIR on the non-zero taps) */
    if (p->n_shaper_taps > 0) {
        int n = p->n_shaper_taps, pos = c->ring_pos;
        c->ring[pos] = r_ahead;
        s = 0.0;
        for (i = 0; i < c->n_sparse; ++i) {
            int idx = pos - c->sparse_idx[i];
            if (idx < 0) {
                idx += n;
            }
            s += c->sparse_val[i] * c->ring[idx];
        }
        c->ring_pos = pos + 1 == n ? 0 : pos + 1;
    } else {
        s = r_ahead;
    }
    /* ZPETC, direct form I */
    if (p->n_zpetc_num > 0) {
        int nn = p->n_zpetc_num, nd = p->n_zpetc_den;
        for (i = nn - 1; i > 0; --i) {
            c->zx[i] = c->zx[i - 1];
        }
        c->zx[0] = s;
        r_loop = 0.0;
        for (i = 0; i < nn; ++i) {
            r_loop += p->zpetc_num[i] * c->zx[i];
        }
        for (i = 1; i < nd; ++i) {
            r_loop -= p->zpetc_den[i] * c->zy[i - 1];
        }
        for (i = nd - 2; i > 0; --i) {
            c->zy[i] = c->zy[i - 1];
        }
        c->zy[0] = r_loop;
    } else {
        r_loop = s;
    }
    if (p->n_learned > 0) {
        r_loop += p->learned[c->learned_pos];
        c->learned_pos = c->learned_pos + 1 == p->n_learned ? 0 : c->learned_pos + 1;
    }
    /* PI */
    e = r_loop - y;
    i_new = c->integ + p->ki1 * e + p->ki0 * c->e_prev;
    if (p->p_filter) {
        /* the proportional path sees y through its low-pass (transposed direct form II),
           started in its steady state at the first measurement (unit DC gain) */
        const double *b = p->p_filter_b, *a = p->p_filter_a;
        double yf;
        if (c->k == 0) {
            c->pf_s[1] = (b[2] - a[1]) * y;
            c->pf_s[0] = (b[1] - a[0]) * y + c->pf_s[1];
        }
        yf = b[0] * y + c->pf_s[0];
        c->pf_s[0] = b[1] * y - a[0] * yf + c->pf_s[1];
        c->pf_s[1] = b[2] * y - a[1] * yf;
        u_pi = p->kp * (r_loop - yf) + i_new;
    } else {
        u_pi = p->kp * e + i_new;
    }
    if (p->feedforward == PIEZOCTL_FF_NONE) {
        v = u_pi;
    } else {
        x_ff = p->ff_scale * r_loop + p->ff_offset;
        c->h_prev = c->h;
        c->q_prev = c->q;
        if (p->inverse_kind == PIEZOCTL_INV_BOUC_WEN) {
            bw_t b = bw_of(p);
            if (p->feedforward == PIEZOCTL_FF_PARALLEL) {
                v = bw_inverse(&b, x_ff, c->h, c->q, p->u_min, p->u_max, &h_after);
                u_ff = v < p->u_min ? p->u_min : (v > p->u_max ? p->u_max : v);
                bw_follow(&b, &c->h, &c->q, u_ff, v, h_after);
                v = u_pi + u_ff;
            } else {
                v = bw_inverse(&b, x_ff + p->series_gain * u_pi, c->h, c->q, p->u_min,
                               p->u_max, &h_after);
            }
        } else {
            if (p->feedforward == PIEZOCTL_FF_PARALLEL) {
                u_ff = pi_inverse(p, c->pi_play, x_ff);
                v = u_pi + u_ff;
            } else {
                for (j = 0; j < p->pi_n_play; ++j) {
                    c->pi_play_prev[j] = c->pi_play[j];
                }
                v = pi_inverse(p, c->pi_play, x_ff + p->series_gain * u_pi);
            }
        }
    }
    /* limiter and anti-windup */
    uc = v < p->u_min ? p->u_min : (v > p->u_max ? p->u_max : v);
    if (p->anti_windup == PIEZOCTL_AW_BACK_CALCULATION) {
        i_new += p->aw_gain * (uc - v);
    } else if (p->anti_windup == PIEZOCTL_AW_CLAMPING && uc != v && (v - uc) * e > 0.0) {
        i_new = c->integ;
    }
    if (p->feedforward == PIEZOCTL_FF_SERIES && p->inverse_kind == PIEZOCTL_INV_BOUC_WEN) {
        bw_t b = bw_of(p);
        bw_follow(&b, &c->h, &c->q, uc, v, h_after);  /* the voltage actually commanded */
    }
    c->sig.u_unlimited = v;
    /* notches after the limiter (transposed direct form II) */
    for (j = 0; j < p->n_notches; ++j) {
        double o = p->notch_b[j][0] * uc + c->notch_s[j][0];
        c->notch_s[j][0] = p->notch_b[j][1] * uc - p->notch_a[j][0] * o + c->notch_s[j][1];
        c->notch_s[j][1] = p->notch_b[j][2] * uc - p->notch_a[j][1] * o;
        uc = o;
    }
    c->integ = i_new;
    c->e_prev = e;
    c->k += 1;
    c->sig.r_loop = r_loop;
    c->sig.x_ff = x_ff;
    c->sig.u_ff = u_ff;
    c->sig.u = uc;
    return uc;
}

double piezoctl_series_feedforward(const piezoctl_t *c)
{
    const piezoctl_params_t *p = &c->p;
    double u;
    if (p->feedforward != PIEZOCTL_FF_SERIES || c->k == 0) {
        return c->sig.u_ff;
    }
    /* the voltage the series inverse gives for the feedforward target alone, from the model
       state before the last sample */
    if (p->inverse_kind == PIEZOCTL_INV_BOUC_WEN) {
        bw_t b = bw_of(p);
        double h_after;
        u = bw_inverse(&b, c->sig.x_ff, c->h_prev, c->q_prev, p->u_min, p->u_max, &h_after);
    } else {
        double plays[PIEZOCTL_MAX_PI_TERMS];
        int j;
        for (j = 0; j < p->pi_n_play; ++j) {
            plays[j] = c->pi_play_prev[j];
        }
        u = pi_inverse(p, plays, c->sig.x_ff);
    }
    return u < p->u_min ? p->u_min : (u > p->u_max ? p->u_max : u);
}

double piezoctl_step_ff(piezoctl_t *c, double r_ahead, double y, double *u_ff)
{
    double u = piezoctl_step(c, r_ahead, y);
    *u_ff = piezoctl_series_feedforward(c);
    return u;
}

void piezoctl_signals(const piezoctl_t *c, piezoctl_signals_t *out)
{
    *out = c->sig;
    out->u_ff = piezoctl_series_feedforward(c);
}
