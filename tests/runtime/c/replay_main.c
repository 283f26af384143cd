/* Replays vectors.csv (r_ahead,y,u) through piezoctl_design from a fresh controller; prints
   the number of rows and max |u - u_expected|; replays a second time after piezoctl_reset and
   checks it is bit-identical. Exit 0 on success, 1 on a failed init or read, 2 on mismatch. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "piezoctl.h"

static piezoctl_t ctl;  /* about 40 kB: static, not on a microcontroller's stack */

static int replay(const char *path, double *max_err, long *rows, double *checksum)
{
    char line[256];
    FILE *f = fopen(path, "r");
    double r, y, u, v;
    if (f == NULL || fgets(line, sizeof line, f) == NULL || strncmp(line, "r_ahead,y,u", 11) != 0) {
        if (f != NULL) {
            fclose(f);
        }
        return 1;
    }
    *max_err = 0.0;
    *rows = 0;
    *checksum = 0.0;
    while (fscanf(f, "%lf,%lf,%lf", &r, &y, &u) == 3) {
        v = piezoctl_step(&ctl, r, y);
        if (fabs(v - u) > *max_err) {
            *max_err = fabs(v - u);
        }
        *checksum += v * (double)(*rows + 1);
        ++*rows;
    }
    fclose(f);
    return 0;
}

int main(int argc, char **argv)
{
    double err, err2, sum, sum2;
    long rows, rows2;
    int rc;
    if (argc != 2) {
        fprintf(stderr, "usage: %s vectors.csv\n", argv[0]);
        return 1;
    }
    rc = piezoctl_init(&ctl, &piezoctl_design);
    if (rc != 0) {
        fprintf(stderr, "piezoctl_init: %s\n", piezoctl_strerror(rc));
        return 1;
    }
    if (replay(argv[1], &err, &rows, &sum) != 0) {
        return 1;
    }
    piezoctl_reset(&ctl);
    if (replay(argv[1], &err2, &rows2, &sum2) != 0) {
        return 1;
    }
    printf("rows %ld preview %d max_err %.3e\n", rows, piezoctl_preview(&piezoctl_design), err);
    return (rows2 == rows && sum2 == sum && err2 == err) ? 0 : 2;
}
