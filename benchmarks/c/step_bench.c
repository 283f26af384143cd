/* Times piezoctl_step over the recorded (r_ahead, y) of vectors.csv: best of 7 passes, from a
   reset controller each pass; prints ns per sample. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "piezoctl.h"

#define N_MAX 100000
static double r[N_MAX], y[N_MAX];
static piezoctl_t ctl;

int main(int argc, char **argv)
{
    char line[256];
    double u, sink = 0.0, best = 1e30;
    long n = 0, k;
    int pass;
    FILE *f;
    struct timespec t0, t1;
    if (argc != 2 || (f = fopen(argv[1], "r")) == NULL || fgets(line, sizeof line, f) == NULL) {
        return 1;
    }
    while (n < N_MAX && fscanf(f, "%lf,%lf,%lf", &r[n], &y[n], &u) == 3) {
        ++n;
    }
    fclose(f);
    if (piezoctl_init(&ctl, &piezoctl_design) != 0 || n == 0) {
        return 1;
    }
    for (pass = 0; pass < 7; ++pass) {
        double dt;
        piezoctl_reset(&ctl);
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t0);
        for (k = 0; k < n; ++k) {
            sink += piezoctl_step(&ctl, r[k], y[k]);
        }
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t1);
        dt = (double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec);
        if (dt < best) {
            best = dt;
        }
    }
    printf("%.2f %ld %g\n", best / (double)n, n, sink);
    return 0;
}
