/*
 * piezostage loop runner (see runner.h). POSIX: clock_nanosleep, sigaction, sched, mlockall.
 */
#define _POSIX_C_SOURCE 200809L

#include "runner.h"

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#include "piezoctl.h"

extern const piezoctl_params_t piezoctl_design;

/* The SIGINT flag: the only global, as a signal handler needs one. */
static volatile sig_atomic_t rt_sigint = 0;

static void rt_on_sigint(int sig)
{
    (void)sig;
    rt_sigint = 1;
}

typedef long long ns_t;

static ns_t rt_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (ns_t)ts.tv_sec * 1000000000LL + (ns_t)ts.tv_nsec;
}

/* Sleep until the absolute time t (ns, CLOCK_MONOTONIC); a signal does not cut it short. */
static void rt_sleep_until(ns_t t)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(t / 1000000000LL);
    ts.tv_nsec = (long)(t % 1000000000LL);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

int rt_check_config(const rt_config_t *c)
{
    if (!(c->period_s > 0.0) || !(c->period_s <= 1.0)) return 1;
    if (!isfinite(c->u_min)) return 2;
    if (!isfinite(c->u_max) || !(c->u_max > c->u_min)) return 3;
    if (!(c->slew_v_per_s > 0.0) || !isfinite(c->slew_v_per_s)) return 4;
    if (!(c->rest_v >= c->u_min && c->rest_v <= c->u_max)) return 5;
    if (!isfinite(c->y_min)) return 6;
    if (!isfinite(c->y_max) || !(c->y_max > c->y_min)) return 7;
    if (c->max_overruns < 0) return 8;
    if (c->priority < 0 || c->priority > 99) return 9;
    if (c->lock_memory != 0 && c->lock_memory != 1) return 10;
    return 0;
}

int rt_preview(void)
{
    return piezoctl_preview(&piezoctl_design);
}

double rt_design_sample_time(void)
{
    return piezoctl_design.sample_time;
}

void rt_design_limits(double *u_min, double *u_max)
{
    *u_min = piezoctl_design.u_min;
    *u_max = piezoctl_design.u_max;
}

const char *rt_stop_text(int stop)
{
    switch (stop) {
    case RT_STOP_COMPLETED: return "completed";
    case RT_STOP_INTERRUPTED: return "interrupted (SIGINT)";
    case RT_STOP_MEASUREMENT_NAN: return "measurement not finite";
    case RT_STOP_MEASUREMENT_RANGE: return "measurement out of range";
    case RT_STOP_OVERRUNS: return "too many overruns";
    case RT_STOP_COMMAND_NAN: return "controller output not finite";
    case RT_STOP_READ_ERROR: return "input error";
    case RT_STOP_WRITE_ERROR: return "output error";
    default: return "unknown";
    }
}

/* Real-time set-up and its undoing; the errno of each refusal goes to the result. */
typedef struct rt_sched {
    int policy;
    struct sched_param param;
    int changed;
    int locked;
    long slack;             /* the thread's timer slack before the run, ns (-1: unknown) */
    struct sigaction old_int;
} rt_sched_t;

static void rt_prefault_stack(void)
{
    volatile unsigned char buf[256 * 1024];
    size_t i;
    for (i = 0; i < sizeof buf; i += 4096) buf[i] = 0;
}

static void rt_enter(const rt_config_t *cfg, rt_sched_t *s, rt_result_t *res)
{
    struct sigaction sa;
    s->changed = 0;
    s->locked = 0;
    res->fifo_errno = 0;
    res->mlock_errno = 0;
    /* first, so that a Ctrl-C during the set-up (mlockall takes a while) stops the run */
    rt_sigint = 0;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = rt_on_sigint;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &s->old_int);
    if (cfg->lock_memory) {
        if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
            s->locked = 1;
            rt_prefault_stack();
        } else {
            res->mlock_errno = errno;
        }
    }
    if (cfg->priority > 0) {
        struct sched_param sp;
        s->policy = sched_getscheduler(0);
        sched_getparam(0, &s->param);
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = cfg->priority;
        if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
            s->changed = 1;
        } else {
            res->fifo_errno = errno;
        }
    }
    s->slack = -1;
#if defined(__linux__) && defined(PR_SET_TIMERSLACK)
    /* normal threads' sleeps may end up to 50 us late by default (timer slack, merged
       wake-ups); SCHED_FIFO threads have none. 1 ns for the run, restored after. */
    s->slack = (long)prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
    prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
#endif
}

static void rt_leave(rt_sched_t *s)
{
    sigaction(SIGINT, &s->old_int, NULL);
#if defined(__linux__) && defined(PR_SET_TIMERSLACK)
    if (s->slack > 0) prctl(PR_SET_TIMERSLACK, (unsigned long)s->slack, 0, 0, 0);
#endif
    if (s->changed) sched_setscheduler(0, s->policy, &s->param);
    if (s->locked) munlockall();
}

static void rt_fill(double *a, long long n, double v)
{
    long long i;
    if (a == NULL) return;
    for (i = 0; i < n; i++) a[i] = v; /* also faults the pages in before the loop */
}

/* one step from u towards target, at most du */
static double rt_toward(double u, double target, double du)
{
    double d = target - u;
    if (d > du) return u + du;
    if (d < -du) return u - du;
    return target; /* exactly: u + (target - u) may round off it */
}

int rt_run(const rt_config_t *cfg, const rt_io_t *io, const double *r, long long n,
           double *log_r, double *log_y, double *log_u, double *log_latency_us,
           double *log_compute_us, rt_result_t *res)
{
    piezoctl_t c;
    rt_sched_t sched;
    ns_t period, deadline, wake, done;
    double du, u_prev, u, y;
    long long k, last, ramp_max, lead;
    int stop, code;

    memset(res, 0, sizeof *res);
    res->stop_value = NAN;
    res->final_output_v = cfg->rest_v;
    if (rt_check_config(cfg) != 0 || n < 1 || r == NULL || log_y == NULL || log_u == NULL
        || log_latency_us == NULL || log_compute_us == NULL)
        return RT_E_CONFIG;
    code = piezoctl_init(&c, &piezoctl_design);
    if (code != 0) {
        res->controller_error = code;
        return RT_E_CONTROLLER;
    }
    lead = piezoctl_preview(&piezoctl_design);
    res->preview = (int)lead;
    rt_fill(log_r, n, NAN);
    rt_fill(log_y, n, NAN);
    rt_fill(log_u, n, NAN);
    rt_fill(log_latency_us, n, NAN);
    rt_fill(log_compute_us, n, NAN);
    period = (ns_t)llround(cfg->period_s * 1e9);
    if (period < 1) period = 1;
    du = cfg->slew_v_per_s * cfg->period_s;
    last = n - 1;
    u_prev = cfg->rest_v;
    stop = RT_STOP_COMPLETED;

    rt_enter(cfg, &sched, res);
    deadline = rt_now() + period;
    for (k = 0; k < n; k++) {
        long long ia = k + lead < last ? k + lead : last;
        rt_sleep_until(deadline);
        wake = rt_now();
        y = NAN;
        if (io->read(io->ctx, &y) != 0) {
            stop = RT_STOP_READ_ERROR;
        } else if (rt_sigint) {
            stop = RT_STOP_INTERRUPTED;
        } else if (!isfinite(y)) {
            stop = RT_STOP_MEASUREMENT_NAN;
            res->stop_value = y;
        } else if (y < cfg->y_min || y > cfg->y_max) {
            stop = RT_STOP_MEASUREMENT_RANGE;
            res->stop_value = y;
        }
        if (stop == RT_STOP_COMPLETED) {
            u = piezoctl_step(&c, r[ia], y);
            if (!isfinite(u)) {
                stop = RT_STOP_COMMAND_NAN;
                res->stop_value = u;
            } else {
                if (u < cfg->u_min) u = cfg->u_min;
                else if (u > cfg->u_max) u = cfg->u_max;
                u = rt_toward(u_prev, u, du);
            }
        }
        if (stop != RT_STOP_COMPLETED) u = rt_toward(u_prev, cfg->rest_v, du);
        if (io->write(io->ctx, u) != 0) stop = RT_STOP_WRITE_ERROR;
        done = rt_now();
        u_prev = u;
        if (log_r != NULL) log_r[k] = r[k];
        log_y[k] = y;
        log_u[k] = u;
        log_latency_us[k] = (double)(wake - deadline) * 1e-3;
        log_compute_us[k] = (double)(done - wake) * 1e-3;
        deadline += period;
        if (done > deadline) res->overruns++;
        if (stop == RT_STOP_COMPLETED && res->overruns > cfg->max_overruns)
            stop = RT_STOP_OVERRUNS;
        if (stop != RT_STOP_COMPLETED) {
            k++;
            break;
        }
    }
    res->samples = k;
    res->stop = stop;
    /* to rest at the slew limit, paced like the loop (nothing is read or logged) */
    ramp_max = (long long)ceil((cfg->u_max - cfg->u_min) / du) + 1;
    while (stop != RT_STOP_WRITE_ERROR && u_prev != cfg->rest_v && res->rest_samples < ramp_max) {
        rt_sleep_until(deadline);
        u = rt_toward(u_prev, cfg->rest_v, du);
        if (io->write(io->ctx, u) != 0) break;
        u_prev = u;
        res->rest_samples++;
        deadline += period;
    }
    res->final_output_v = u_prev;
    rt_leave(&sched);
    return RT_OK;
}

long long rt_baseline(const rt_config_t *cfg, long long n, double *log_latency_us,
                      rt_result_t *res)
{
    rt_sched_t sched;
    ns_t period, deadline, wake;
    long long k;

    memset(res, 0, sizeof *res);
    res->stop_value = NAN;
    if (rt_check_config(cfg) != 0 || n < 1 || log_latency_us == NULL) return -1;
    rt_fill(log_latency_us, n, NAN);
    period = (ns_t)llround(cfg->period_s * 1e9);
    if (period < 1) period = 1;
    rt_enter(cfg, &sched, res);
    deadline = rt_now() + period;
    for (k = 0; k < n; k++) {
        rt_sleep_until(deadline);
        wake = rt_now();
        log_latency_us[k] = (double)(wake - deadline) * 1e-3;
        deadline += period;
        if (rt_now() > deadline) res->overruns++;
        if (rt_sigint) {
            k++;
            res->stop = RT_STOP_INTERRUPTED;
            break;
        }
    }
    res->samples = k;
    rt_leave(&sched);
    return res->overruns;
}
