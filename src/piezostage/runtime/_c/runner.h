/*
 * piezostage loop runner: runs an exported piezoctl design at a fixed period.
 *
 * The loop wakes on an absolute deadline grid t_k = t_0 + k T (clock_nanosleep with
 * TIMER_ABSTIME on CLOCK_MONOTONIC), reads the measurement, calls piezoctl_step on the
 * design compiled with it (the `piezoctl_design` of the export's piezoctl_params.c), limits the
 * command (voltage range, slew rate) and writes it. Input and output go through two callbacks
 * (the virtual stage's compiled kernel, or Comedi), so the same loop drives either.
 *
 * Safety, whatever the controller does: the command written is always inside
 * [u_min, u_max] and changes by at most slew_v_per_s * T per sample. On SIGINT, on a NaN or
 * out-of-range measurement, on a non-finite controller output, on an I/O error and after more
 * than max_overruns overruns, the loop stops and ramps the output to rest_v at the slew limit
 * (paced like the loop); it does the same after the last sample.
 *
 * Every sample taken is logged in caller-provided arrays (no I/O and no allocation in the
 * loop). SI units except the timing columns (microseconds).
 */
#ifndef PIEZOSTAGE_RUNNER_H
#define PIEZOSTAGE_RUNNER_H

#ifdef __cplusplus
extern "C" {
#endif

/* cdef-begin */
/* why the loop stopped */
#define RT_STOP_COMPLETED 0          /* every reference sample ran */
#define RT_STOP_INTERRUPTED 1        /* SIGINT (Ctrl-C) */
#define RT_STOP_MEASUREMENT_NAN 2    /* the measurement was NaN or infinite */
#define RT_STOP_MEASUREMENT_RANGE 3  /* the measurement left [y_min, y_max] */
#define RT_STOP_OVERRUNS 4           /* more than max_overruns overruns */
#define RT_STOP_COMMAND_NAN 5        /* the controller returned NaN or infinity */
#define RT_STOP_READ_ERROR 6         /* the input callback failed */
#define RT_STOP_WRITE_ERROR 7        /* the output callback failed */

/* errors of rt_run (nothing ran) */
#define RT_OK 0
#define RT_E_CONFIG 1                /* a setting out of range (see rt_check_config) */
#define RT_E_CONTROLLER 2            /* piezoctl_init refused the design (rt_result.controller_error) */

typedef struct rt_config {
    double period_s;       /* T, s (> 0) */
    double u_min;          /* V, lowest command written */
    double u_max;          /* V, highest command written */
    double slew_v_per_s;   /* V/s, largest command change per second (> 0) */
    double rest_v;         /* V, safe output, in [u_min, u_max]; the output is there at start */
    double y_min;          /* m, lowest acceptable measurement */
    double y_max;          /* m, highest acceptable measurement */
    long long max_overruns; /* stop after more than this many overruns (>= 0) */
    int priority;          /* SCHED_FIFO priority 1..99 for the loop; 0: leave the policy */
    int lock_memory;       /* 1: mlockall(MCL_CURRENT | MCL_FUTURE) during the run */
} rt_config_t;

typedef struct rt_io {
    int (*read)(void *ctx, double *y);   /* measured position, m; 0 on success */
    int (*write)(void *ctx, double u);   /* command, V; 0 on success */
    void *ctx;
} rt_io_t;

typedef struct rt_result {
    long long samples;        /* rows logged (samples whose measurement was taken) */
    long long overruns;       /* samples whose output was written after the next deadline */
    int stop;                 /* RT_STOP_* */
    double stop_value;        /* the measurement or command that caused the stop (else NaN) */
    long long rest_samples;   /* outputs written after the last row to reach rest_v */
    double final_output_v;    /* last command written, V */
    int controller_error;     /* piezoctl_init's code when rt_run returns RT_E_CONTROLLER */
    int fifo_errno;           /* 0: SCHED_FIFO obtained (or not asked: priority 0) */
    int mlock_errno;          /* 0: memory locked (or not asked) */
    int preview;              /* samples of preview of the design */
} rt_result_t;

int rt_check_config(const rt_config_t *cfg);    /* 0, or the 1-based index of the bad field */
int rt_preview(void);                           /* piezoctl_preview(&piezoctl_design) */
double rt_design_sample_time(void);             /* piezoctl_design.sample_time, s */
void rt_design_limits(double *u_min, double *u_max); /* the design's command limits, V */
const char *rt_stop_text(int stop);
/* Run the design over the reference r[0..n-1] (m). The log arrays hold n doubles each
   (log_r may be NULL); row k: reference r[k], measurement (m), command written (V), wake-up
   latency after the deadline (us), time from wake-up to the command written (us). */
int rt_run(const rt_config_t *cfg, const rt_io_t *io, const double *r, long long n,
           double *log_r, double *log_y, double *log_u, double *log_latency_us,
           double *log_compute_us, rt_result_t *res);
/* A plain paced loop, no controller and no I/O (the latency baseline of the benchmark):
   n wake-ups on the same grid and scheduling, latency of each in us; returns overruns. */
long long rt_baseline(const rt_config_t *cfg, long long n, double *log_latency_us,
                      rt_result_t *res);
/* cdef-end */

#ifdef __cplusplus
}
#endif

#endif /* PIEZOSTAGE_RUNNER_H */
