/* Brent-Dekker bracketing root finder (see fr_roots.h). */
#include "fr_roots.h"

#include <float.h>
#include <math.h>

/* Boundary of {f < 0} in the bracket [x_ok, x_ev] by Brent's method (Brent 1973, ch. 4). */
int fr_brent(FrScalarFn f, const void *ctx, double *x_ok, double f_ok, double *x_ev, double f_ev, double xtol) {
    double a = *x_ok, fa = f_ok; /* previous iterate */
    double b = *x_ev, fb = f_ev; /* current best estimate */
    double c = a, fc = fa;       /* contrapoint: (fb < 0) != (fc < 0) */
    double d = b - a, e = d;     /* last and second-to-last steps */
    int n = 0;
    while (n < FR_BRENT_MAX_ITER) {
        if ((fb < 0.0) == (fc < 0.0)) {
            c = a;
            fc = fa;
            d = e = b - a;
        }
        if (fabs(fc) < fabs(fb)) {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        const double tol = 2.0 * DBL_EPSILON * fabs(b) + 0.5 * xtol;
        const double m = 0.5 * (c - b);
        if (fabs(m) <= tol) break;
        if (fabs(e) >= tol && fabs(fa) > fabs(fb)) {
            double p, q;
            const double s = fb / fa;
            if (a == c) { /* secant */
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else { /* inverse quadratic interpolation */
                const double qa = fa / fc, r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if (p > 0.0)
                q = -q;
            else
                p = -p;
            if (2.0 * p < fmin(3.0 * m * q - fabs(tol * q), fabs(e * q))) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += fabs(d) > tol ? d : (m > 0.0 ? tol : -tol);
        fb = f(ctx, b);
        ++n;
    }
    if ((fb < 0.0) == (fc < 0.0)) c = a; /* iteration cap reached right after an evaluation */
    if (fb < 0.0) {
        *x_ev = b;
        *x_ok = c;
    } else {
        *x_ok = b;
        *x_ev = c;
    }
    return n;
}
