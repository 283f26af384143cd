/* The runtime's inline expm1 (bw_expm1 in piezoctl.c, a static function: the source is
   included) against expm1l, the long double expm1 (64-bit significand on x86-64: its own
   error is below 1e-19 relative, far below the double ulp checked), on 2,000,001 points of
   [-0.32, 0.32] (the Taylor branch covers |x| <= 0.28, libm's expm1 the rest) and at the
   branch's ends. Prints the largest error in units of the result's last place and the count of
   points. */
#include "piezoctl.c"

#include <float.h>
#include <stdio.h>

static double ulp_error(double x)
{
    long double ref = expm1l((long double)x);
    double got = bw_expm1(x), r = (double)ref;
    double ulp = nextafter(fabs(r), HUGE_VAL) - fabs(r);
    if (ref == 0.0L) {
        return got == 0.0 ? 0.0 : HUGE_VAL;
    }
    return (double)(fabsl((long double)got - ref) / (long double)ulp);
}

int main(void)
{
    const double ends[] = {0.28, -0.28, 0.28 * (1.0 + DBL_EPSILON), -0.28 * (1.0 + DBL_EPSILON),
                           1e-300, -1e-300, 5e-324, 1e-8, -1e-8};
    double worst = 0.0, e;
    long i, n = 0;
    for (i = -1000000; i <= 1000000; ++i) {
        e = ulp_error(0.32 * (double)i / 1e6);
        worst = e > worst ? e : worst;
        ++n;
    }
    for (i = 0; i < (long)(sizeof ends / sizeof ends[0]); ++i) {
        e = ulp_error(ends[i]);
        worst = e > worst ? e : worst;
        ++n;
    }
    printf("%.4f %ld\n", worst, n);
    return 0;
}
