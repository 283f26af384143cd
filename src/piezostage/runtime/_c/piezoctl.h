/*
 * piezoctl: the piezostage tracking controller as a C99 runtime.
 *
 * One call per sample computes the command from the newest reference sample and the
 * measurement. Covers every controller `piezostage track` designs: PI (Tustin or ZOH) with
 * anti-windup (back-calculation, clamping, none), the command limiter, up to two notches on the
 * command, a ZV/ZVD input shaper and a ZPETC filter with preview on the reference, a learned
 * feedforward table added to the loop reference, and a hysteresis inverse (Bouc-Wen with play,
 * solved per sample, or a Prandtl-Ishlinskii inverse) in series with the PI or in parallel.
 *
 * Fixed-size state, no heap, no globals, re-entrant, double precision, only <math.h>.
 * SI units: m, V, s.
 *
 * Per sample k:
 *   r_ahead = r[k + P]                  (P = piezoctl_preview(p), the reference is known ahead)
 *   s       = shaper FIR over the last n_shaper_taps r_ahead values   (r_shaped[k + p_z])
 *   r_loop  = zpetc_num / zpetc_den applied to s (direct form I)     (ZPETC output for k)
 *             + learned[k mod n_learned]
 *   e       = r_loop - y
 *   I       = I_prev + ki1 e + ki0 e_prev;  u_pi = kp e + I
 *             (with p_filter: u_pi = kp (r_loop - F y) + I, F a low-pass on y)
 *   x_ff    = ff_scale r_loop + ff_offset                             (hysteretic target, m)
 *   none:     v = u_pi
 *   parallel: v = u_pi + H^-1(x_ff)   (the inverse's own model state follows its own output)
 *   series:   v = H^-1(x_ff + series_gain u_pi)   (model state follows the limited command)
 *   u       = notches(clamp(v, u_min, u_max)), anti-windup on clamp(v) - v
 * Before the first sample the reference is taken as held at the first r_ahead received (the
 * filters start in their steady state there).
 */
#ifndef PIEZOCTL_H
#define PIEZOCTL_H

#ifdef __cplusplus
extern "C" {
#endif

/* cdef-begin (the Python side reads the declarations from here to cdef-end) */
/* buffer sizes: a small target may define smaller ones (-DPIEZOCTL_MAX_SHAPER_TAPS=128 ...)
   when compiling every file; piezoctl_init refuses a design that does not fit */
#define PIEZOCTL_MAX_NOTCHES 2
#ifndef PIEZOCTL_MAX_SHAPER_TAPS
#define PIEZOCTL_MAX_SHAPER_TAPS 1024
#endif
#ifndef PIEZOCTL_MAX_ZPETC
#define PIEZOCTL_MAX_ZPETC 48
#endif
#ifndef PIEZOCTL_MAX_PREVIEW
#define PIEZOCTL_MAX_PREVIEW 1024
#endif
#ifndef PIEZOCTL_MAX_PI_TERMS
#define PIEZOCTL_MAX_PI_TERMS 32
#endif

/* anti_windup */
#define PIEZOCTL_AW_NONE 0
#define PIEZOCTL_AW_BACK_CALCULATION 1
#define PIEZOCTL_AW_CLAMPING 2
/* feedforward */
#define PIEZOCTL_FF_NONE 0
#define PIEZOCTL_FF_PARALLEL 1
#define PIEZOCTL_FF_SERIES 2
/* inverse_kind */
#define PIEZOCTL_INV_BOUC_WEN 0
#define PIEZOCTL_INV_PRANDTL_ISHLINSKII 1

/* error codes of piezoctl_init (0: success) */
#define PIEZOCTL_OK 0
#define PIEZOCTL_E_NULL 1
#define PIEZOCTL_E_NONFINITE 2
#define PIEZOCTL_E_LIMITS 3
#define PIEZOCTL_E_SAMPLE_TIME 4
#define PIEZOCTL_E_GAIN 5
#define PIEZOCTL_E_ANTI_WINDUP 6
#define PIEZOCTL_E_NOTCH_COUNT 7
#define PIEZOCTL_E_NOTCH_UNSTABLE 8
#define PIEZOCTL_E_SHAPER 9
#define PIEZOCTL_E_ZPETC 10
#define PIEZOCTL_E_ZPETC_UNSTABLE 11
#define PIEZOCTL_E_PREVIEW 12
#define PIEZOCTL_E_FEEDFORWARD 13
#define PIEZOCTL_E_BOUC_WEN 14
#define PIEZOCTL_E_PRANDTL_ISHLINSKII 15
#define PIEZOCTL_E_LEARNED 16
#define PIEZOCTL_E_P_FILTER 17
#define PIEZOCTL_N_ERRORS 18

typedef struct piezoctl_params {
    double sample_time;      /* Ts, sample period, s (> 0) */
    /* PI: u_pi = kp e_k + I_k, I_k = I_{k-1} + ki1 e_k + ki0 e_{k-1} */
    double kp;               /* proportional gain, V/m, >= 0 */
    double ki1;              /* integrator weight of e_k: ki Ts w1, V/m (Tustin w1 = 1/2, ZOH 0) */
    double ki0;              /* integrator weight of e_{k-1}: ki Ts w0, V/m (Tustin 1/2, ZOH 1) */
    int anti_windup;         /* anti-windup: 0 none, 1 back-calculation, 2 clamping */
    double aw_gain;          /* back-calculation gain Ts / Tt (Tt tracking time), in [0, 1] */
    /* command limiter (the amplifier's range); anti-windup acts on clamp(v) - v */
    double u_min;            /* lowest command, V (u_min < u_max) */
    double u_max;            /* highest command, V */
    /* notches on the limited command: (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) */
    int n_notches;           /* number of notches, 0 .. PIEZOCTL_MAX_NOTCHES */
    double notch_b[PIEZOCTL_MAX_NOTCHES][3];   /* b0, b1, b2 of each notch */
    double notch_a[PIEZOCTL_MAX_NOTCHES][2];   /* a1, a2 of each notch (a0 = 1) */
    /* input shaper: FIR taps over r_ahead, summing to 1 (0 taps: off) */
    int n_shaper_taps;       /* number of FIR taps, 0 .. PIEZOCTL_MAX_SHAPER_TAPS */
    int shaper_advance;      /* samples of preview the shaper uses, 0 <= a < n_shaper_taps:
                                the rounded centroid of a Singer-Seering shaper, the centre
                                tap (half-length) of a zero-phase one */
    double shaper_taps[PIEZOCTL_MAX_SHAPER_TAPS];   /* tap i weighs r_ahead of i samples ago */
    /* ZPETC: z^p num(z^-1) / den(z^-1), ascending powers of z^-1 (n_zpetc_num = 0: off) */
    int n_zpetc_num;         /* numerator length, 0 .. PIEZOCTL_MAX_ZPETC */
    int n_zpetc_den;         /* denominator length, 1 .. PIEZOCTL_MAX_ZPETC when on */
    int zpetc_preview;       /* p, samples of preview of the ZPETC */
    double zpetc_num[PIEZOCTL_MAX_ZPETC];   /* numerator, ascending powers of z^-1 */
    double zpetc_den[PIEZOCTL_MAX_ZPETC];   /* denominator, zpetc_den[0] = 1 */
    /* learned feedforward (m), added to r_loop: learned[k mod n_learned] (0: none) */
    const double *learned;   /* table of learned positions, m */
    int n_learned;           /* its length (0: none) */
    /* hysteresis feedforward */
    int feedforward;         /* structure: 0 none, 1 parallel, 2 series */
    int inverse_kind;        /* inverse: 0 Bouc-Wen, 1 Prandtl-Ishlinskii */
    double ff_scale;         /* x_ff = ff_scale r_loop + ff_offset; dimensionless */
    double ff_offset;        /* target offset (the model's rest position), m */
    double series_gain;      /* series target x_ff + series_gain u_pi, m/V */
    /* Bouc-Wen inverse (piezostage's convention x_h = d u - h) */
    double bw_d;             /* voltage-to-displacement coefficient d, m/V, > 0 */
    double bw_alpha;         /* alpha, dimensionless, > 0 */
    double bw_beta;          /* beta, 1/V (n = 1) */
    double bw_gamma;         /* gamma, 1/V (n = 1), beta + gamma > 0 */
    double bw_n;             /* smoothness exponent n, >= 1 */
    double bw_du_max;        /* largest Heun sub-step of the operator, V, > 0 */
    double bw_play;          /* play half-width ahead of the state, V, >= 0 */
    double bw_h0;            /* initial model state h, m */
    double bw_q0;            /* initial play output q, V */
    /* Prandtl-Ishlinskii inverse: z = sum ws_i dz(x - x_offset; rs_i),
       u = u_offset + sum wp_j F_{rp_j}[z] (play operators from their initial outputs) */
    int pi_n_play;           /* play terms, 1 .. PIEZOCTL_MAX_PI_TERMS */
    int pi_n_deadzone;       /* dead-zone terms, 1 .. PIEZOCTL_MAX_PI_TERMS */
    double pi_play_thresholds[PIEZOCTL_MAX_PI_TERMS];   /* rp_j, m, >= 0 */
    double pi_play_weights[PIEZOCTL_MAX_PI_TERMS];      /* wp_j, V/m */
    double pi_play_initial[PIEZOCTL_MAX_PI_TERMS];      /* initial play outputs, m */
    double pi_deadzone_thresholds[PIEZOCTL_MAX_PI_TERMS];  /* rs_i, m */
    double pi_deadzone_weights[PIEZOCTL_MAX_PI_TERMS];     /* ws_i, dimensionless */
    double pi_u_offset;      /* voltage offset added to the sum, V */
    double pi_x_offset;      /* position offset subtracted from x, m */
    double pi_x_min;         /* the target x is held to [pi_x_min, pi_x_max], m: what the
                                model reaches between the voltage limits; equal: no limit */
    double pi_x_max;         /* upper end of that range, m */
    /* low-pass on the measurement the PI's proportional path sees (the integrator sees the
       raw error): u_pi = kp (r_loop - yf) + I, yf = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1
       + a2 z^-2) y, starting in its steady state at the first y */
    int p_filter;            /* 0 off (u_pi = kp e + I), 1 on */
    double p_filter_b[3];    /* b0, b1, b2, summing to 1 + a1 + a2 (unit DC gain) */
    double p_filter_a[2];    /* a1, a2 (a0 = 1), a stable pair */
} piezoctl_params_t;

/* Signals of the last step (for logs and simulations), SI units. */
typedef struct piezoctl_signals {
    double r;                /* reference sample k (r_ahead delayed by the preview), m */
    double r_loop;           /* loop reference after shaper, ZPETC and learned table, m */
    double x_ff;             /* hysteretic displacement target of the feedforward, m */
    double u_ff;             /* feedforward voltage for x_ff alone (0 without), V; in the
                                state, series: 0 (piezoctl_signals computes it) */
    double u_unlimited;      /* controller output before the limiter, V */
    double u;                /* command returned, V */
} piezoctl_signals_t;

typedef struct piezoctl {
    piezoctl_params_t p;     /* copy of the parameters */
    long long k;             /* samples since init or reset */
    int preview;             /* P */
    /* PI */
    double integ, e_prev;
    /* notches (transposed direct form II) */
    double notch_s[PIEZOCTL_MAX_NOTCHES][2];
    /* reference delay line (r_ahead -> r) and shaper ring */
    double delay[PIEZOCTL_MAX_PREVIEW + 1];
    int delay_pos;
    double ring[PIEZOCTL_MAX_SHAPER_TAPS];
    int ring_pos;
    int n_sparse;            /* the shaper's non-zero taps */
    int sparse_idx[PIEZOCTL_MAX_SHAPER_TAPS];
    double sparse_val[PIEZOCTL_MAX_SHAPER_TAPS];
    int learned_pos;
    /* ZPETC direct form I histories */
    double zx[PIEZOCTL_MAX_ZPETC];
    double zy[PIEZOCTL_MAX_ZPETC];
    /* Bouc-Wen model states: h (m), play output q (V); before this sample's update too */
    double h, q, h_prev, q_prev;
    /* Prandtl-Ishlinskii play outputs */
    double pi_play[PIEZOCTL_MAX_PI_TERMS];
    double pi_play_prev[PIEZOCTL_MAX_PI_TERMS];
    piezoctl_signals_t sig;
    /* the proportional path's low-pass (transposed direct form II) */
    double pf_s[2];
} piezoctl_t;

int piezoctl_init(piezoctl_t *c, const piezoctl_params_t *p);  /* 0, or an error code */
double piezoctl_step(piezoctl_t *c, double r_ahead, double y);  /* command, V */
void piezoctl_reset(piezoctl_t *c);                             /* back to the state after init */
int piezoctl_preview(const piezoctl_params_t *p);               /* shaper advance + ZPETC preview */
const char *piezoctl_strerror(int code);
/* extra API */
void piezoctl_signals(const piezoctl_t *c, piezoctl_signals_t *out);
/* series feedforward: the voltage for the feedforward target alone (signals.u_ff, which the
   step does not compute in series, to keep its time down); otherwise c->sig.u_ff */
double piezoctl_series_feedforward(const piezoctl_t *c);
/* piezoctl_step and the feedforward voltage of that step (piezoctl_signals' u_ff) in one call,
   for simulations */
double piezoctl_step_ff(piezoctl_t *c, double r_ahead, double y, double *u_ff);
int piezoctl_check(const piezoctl_params_t *p);                 /* init's checks alone */
/* cdef-end */

/* The exported design: defined in piezoctl_params.c, written by `piezostage export`. */
extern const piezoctl_params_t piezoctl_design;

#ifdef __cplusplus
}
#endif

#endif /* PIEZOCTL_H */
