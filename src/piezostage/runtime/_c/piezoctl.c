/*
 * piezoctl: the piezostage tracking controller, C99 (see piezoctl.h for the equations).
 *
 * The Bouc-Wen functions below are the per-sample arithmetic of piezostage.hysteresis
 * (_rate, bw_increment, _substep_count, _block, _substeps, play, _model_step,
 * inverse_voltage): Heun sub-steps in the input variable; for n = 1 the sub-steps of a move in
 * closed form with exact derivatives and Halley's method on them, else Newton.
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

/* ceil(|du| / du_max) (with inv_du_max = 1 / du_max, |du| / du_max < 2^62), no libm call */
static long bw_substep_count(double du, double inv_du_max)
{
    double t = fabs(du) * inv_du_max;
    long m = (long)t;
    return (double)m < t ? m + 1 : m;
}

/* n >= 1 Heun sub-steps of size st from h on one branch while the sign sg of h holds
   (k(h) = a - c h, c = beta s + gamma sg): each is the affine map h -> h + st k(h) (1 - x / 2),
   x = c st, of slope A = 1 - x + x^2 / 2, so the first n - 1 compose to
   h + st k(h) (1 - x / 2) (1 + A + ... + A^(n - 2)) (O(log n) by squaring, no division by c)
   and the last is taken as in bw_increment. Returns 0 (nothing written) where x > 1 or the
   last predictor, the farthest point the rates see (they move monotonically), has left the
   sign sg; else 1 with *hn, *pn = A^(n - 1) and *qn = A^(n - 2) (0 for n = 1). */
static int bw_block(double a, double c, double sg, double h, double st, long n, double *hn,
                    double *pn, double *qn)
{
    const double x = c * st;
    double an, p = 1.0, g = 0.0, q = 0.0, base, gbase, h1, k2, hp;
    long k;
    if (!(x <= 1.0)) {
        return 0;
    }
    an = 1.0 - x + 0.5 * x * x;
    if (n >= 2) {  /* A^(n - 2) and 1 + A + ... + A^(n - 3), by squaring */
        base = an;
        gbase = 1.0;
        for (k = n - 2; k > 0; k >>= 1) {
            if (k & 1) {
                g += p * gbase;
                p *= base;
            }
            gbase *= 1.0 + base;
            base *= base;
        }
        g += p;
        q = p;
        p *= an;
    }
    h1 = h + st * (a - c * h) * (1.0 - 0.5 * x) * g;
    k2 = a - c * h1;
    hp = h1 + st * k2;
    if (sg * hp < 0.0) {
        return 0;
    }
    *hn = h1 + 0.5 * st * (k2 + (a - c * hp));
    *pn = p;
    *qn = q;
    return 1;
}

/* n = 1: h after m >= 1 Heun sub-steps of size st = du inv_m (inv_m = 1 / m) on the branch
   s = sign(du), the arithmetic of bw_increment to round-off, with *dh and *d2h the first and
   second derivatives of h_m in du at fixed m. On one branch (bw_block)
   dh = (1 - x) A^(m - 1) k(h) and d2h = -(c k(h) / m) (A^(m - 1) + (m - 1) (1 - x)^2 A^(m - 2)).
   Where h crosses 0 within the move: the sub-steps before it one by one in the affine form
   (while the predictor keeps the sign of h), those across it as in bw_increment, the rest in
   closed form with the new sign, with the first derivative only. Returns 1 for one branch, 0
   across 0 (then *d2h = 0: not known). */
static int bw_substeps(const bw_t *b, double h, double du, long m, double inv_m, double *hm,
                       double *dh, double *d2h)
{
    const double a = b->alpha * b->d;
    const double s = du > 0.0 ? 1.0 : -1.0;
    const double st = du * inv_m;
    double sg = h > 0.0 ? 1.0 : (h < 0.0 ? -1.0 : s);  /* at h = 0 the predictor has sign s */
    double c = b->beta * s + b->gamma * sg;
    double x = c * st;
    double k1 = a - c * h;
    double p, q, an, dv, k2, hp, dk1, dk2, dp;
    long j;
    if (bw_block(a, c, sg, h, st, m, hm, &p, &q)) {
        *dh = (1.0 - x) * p * k1;
        *d2h = -c * k1 * inv_m * (p + (double)(m - 1) * (1.0 - x) * (1.0 - x) * q);
        return 1;
    }
    dv = 0.0;  /* d h_j / d du */
    j = 0;
    if (x <= 1.0) {
        an = 1.0 - x + 0.5 * x * x;
        while (j < m && sg * (h + st * (a - c * h)) >= 0.0) {
            k1 = a - c * h;
            dv = an * dv + (1.0 - x) * k1 * inv_m;
            h = h + st * k1 * (1.0 - 0.5 * x);
            ++j;
        }
    }
    while (j < m) {
        sg = h > 0.0 ? 1.0 : (h < 0.0 ? -1.0 : s);
        c = b->beta * s + b->gamma * sg;
        x = c * st;
        k1 = a - c * h;
        if (sg * (h + st * k1) >= 0.0 && bw_block(a, c, sg, h, st, m - j, hm, &p, &q)) {
            *dh = (1.0 - x + 0.5 * x * x) * p * dv
                  + (double)(m - j) * inv_m * (1.0 - x) * p * k1;
            *d2h = 0.0;
            return 0;
        }
        /* a sub-step across 0, as in bw_increment; k' = -(beta s + gamma sign h) */
        k1 = bw_rate(b, h, s);
        dk1 = -(b->beta * s + b->gamma * (h >= 0.0 ? 1.0 : -1.0));
        hp = h + st * k1;
        k2 = bw_rate(b, hp, s);
        dk2 = -(b->beta * s + b->gamma * (hp >= 0.0 ? 1.0 : -1.0));
        dp = dv + k1 * inv_m + st * dk1 * dv;
        dv = dv + 0.5 * ((k1 + k2) * inv_m + st * (dk1 * dv + dk2 * dp));
        h = h + 0.5 * st * (k1 + k2);
        ++j;
    }
    *hm = h;
    *dh = dv;
    *d2h = 0.0;
    return 0;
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

/* the model state follows the voltage u (see hysteresis_step); for n = 1 the increment in
   closed form (bw_substeps, equal to bw_increment to round-off) */
static void bw_step(const bw_t *b, double *h, double *q, double u)
{
    double qn = play_op(*q, u, b->r);
    double du = qn - *q;
    if (b->n == 1.0 && du != 0.0) {
        long m = bw_substep_count(du, b->inv_du_max);
        double dh, d2h;
        (void)bw_substeps(b, *h, du, m, 1.0 / (double)m, h, &dh, &d2h);
    } else {
        *h = bw_increment(b, *h, du);
    }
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
    double inv_m = 1.0;
    long m = 0;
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
    dq = 0.0;
    if (b->n == 1.0) {
        /* one Heun sub-step makes x_h(edge + dq) a quadratic in dq for a given sign sg of the
           predictor h + dq k1 (taken at the first-order root e / (d - k1)): within one
           sub-step its root is the answer. Beyond, m sub-steps add
           c^2 k1 (1 - 1 / m^2) dq^3 / 6 to the increment (third order in dq); one Newton step
           on that cubic from the root starts Halley below */
        double k1 = bw_rate(b, h, s);
        double sg = (d - k1) * (h * (d - k1) + e * k1) >= 0.0 ? 1.0 : -1.0;
        double cc = b->beta * s + b->gamma * sg;
        double qa = 0.5 * cc * k1;
        double qb = d - 0.5 * (k1 + (b->alpha * d - cc * h));
        double disc = qb * qb + 4.0 * qa * e;
        if (qb > 0.0 && disc > 0.0) {
            double sq = sqrt(disc);
            double w = 2.0 * e / ((qb + sq) * sq);  /* root / sq: one division for both */
            double root = w * sq;
            if (s * root >= 0.0 && s * root <= s * span
                && (h + root * k1 >= 0.0) == (sg > 0.0)) {
                if (fabs(root) <= b->du_max) {  /* h' as bw_increment's single sub-step */
                    *h_after = h + 0.5 * root * (k1 + bw_rate(b, h + root * k1, s));
                    return edge + root;
                }
                m = bw_substep_count(root, b->inv_du_max);
                inv_m = 1.0 / (double)m;
                dq = root + cc * cc * k1 * (1.0 - inv_m * inv_m) * (1.0 / 6.0) * root * root * w;
            }
        }
    }
    if (dq == 0.0) {
        slope = d - bw_rate(b, h, s);
        dq = slope > 1e-3 * d ? e / slope : e / d;
        m = 0;
    }
    if (s * dq > s * span) {
        hb = bw_increment(b, h, span);
        res = d * bound - hb - xd;
        if (s * res <= 0.0) {  /* the bound does not reach the target: a voltage past it */
            return bound - res / d;
        }
        dq = 0.5 * span;
    }
    tol = 1e-12 * (1.0 + fabs(edge));
    if (b->n == 1.0) {
        /* Halley (Newton where the second derivative is not known) on the exact m-sub-step
           increment with its exact derivatives, at fixed m; m is checked against
           bw_increment's at the end (the root may lie beyond a sub-step boundary) */
        const double cmax = fabs(b->beta) + fabs(b->gamma);
        double f2, step, dh;
        long m_end;
        int closed;
        if (bw_substep_count(dq, b->inv_du_max) != m) {
            m = bw_substep_count(dq, b->inv_du_max);
            m = m < 1 ? 1 : m;
            inv_m = 1.0 / (double)m;
        }
        for (it = 0; it < 8; ++it) {
            closed = bw_substeps(b, h, dq, m, inv_m, &hn, &dh, &f2);
            res = d * (edge + dq) - hn - xd;
            jac = d - dh;
            f2 = -f2;  /* f = d (edge + dq) - h_m - xd: f' = jac, f'' = f2 */
            if (jac < 1e-3 * d) {
                jac = 1e-3 * d;
                closed = 0;
            }
            if (closed && res * f2 <= jac * jac) {
                step = 2.0 * res * jac / (2.0 * jac * jac - res * f2);
            } else {
                closed = 0;
                step = res / jac;
            }
            dq_new = dq - step;
            if (s * dq_new > s * span) {
                /* past the bound: a voltage past it if the bound does not reach the target,
                   else go on from halfway to it */
                hb = bw_increment(b, h, span);
                res = d * bound - hb - xd;
                if (s * res <= 0.0) {
                    return bound - res / d;
                }
                dq = 0.5 * (dq + span);
                continue;
            }
            if (s * dq_new <= 0.0) {
                dq_new = 0.5 * dq;
            }
            /* stop when this step is below the tolerance or, after a Halley step, when the
               next would be: |next| <= (|f''| / f') (|f''| / f' + |c|) |step|^3 bounds the
               cubic convergence constant f''^2 / (4 f'^2) - f''' / (6 f') (|f'''| <~ |c f''|) */
            step = dq_new - dq;
            dq = dq_new;
            if (fabs(step) <= tol
                || (closed && fabs(f2) * (fabs(f2) + cmax * jac) * fabs(step * step * step)
                                  <= 0.1 * tol * jac * jac)) {
                m_end = bw_substep_count(dq, b->inv_du_max);
                if (m_end == m || m_end == 0) {
                    /* h' from the last evaluation's Taylor expansion (f2 = 0 where unknown):
                       the neglected terms are below the stop's own bound times f' */
                    *h_after = hn + step * (dh - 0.5 * step * f2);
                    return edge + dq;
                }
                m = m_end;  /* the root lies beyond a sub-step boundary */
                inv_m = 1.0 / (double)m;
            }
        }
        return edge + dq;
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
    u_pi = p->kp * e + i_new;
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
