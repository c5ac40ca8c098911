/* Three-pulse design: Eq. 26 linear algebra, a pivoted 3x3 solve and the 2-norm condition number (Kim & Singh 2005); see pd_internal.h and pulse_design.h. */
#include "pd_internal.h"

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------------------------------------ */
/* Eq. 26: constraint matrix, its conditioning and a pivoted 3x3 solve                              */

/* 2-norm condition number of a 3x3 matrix from the invariants of E^T E: the characteristic polynomial
 * lambda^3 - c2 lambda^2 + c1 lambda - c0 with c2 = |E|_F^2, c1 = sum of squared 2x2 minors
 * (Cauchy-Binet), c0 = det^2. The largest root by Newton from c2 (monotone: the cubic is convex right
 * of c2/3 <= lambda_max <= c2), the other two from their product c0/lambda_max and sum
 * (c1 - c0/lambda_max)/lambda_max, both free of cancellation. det is passed in exactly (closed form). */
double pd_cond2_3x3(const double E[9], double det)
{
    double c2 = 0.0, c1 = 0.0, c0 = det * det, lam, prod, sum, disc, lam2, lam3;
    int i, j, k, l, it;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) c2 += E[3 * i + j] * E[3 * i + j];
    for (i = 0; i < 3; ++i)
        for (j = i + 1; j < 3; ++j)
            for (k = 0; k < 3; ++k)
                for (l = k + 1; l < 3; ++l) {
                    double m = E[3 * i + k] * E[3 * j + l] - E[3 * i + l] * E[3 * j + k];
                    c1 += m * m;
                }
    if (!(c0 > 0.0)) return INFINITY;
    lam = c2;
    for (it = 0; it < 200; ++it) {
        double pv = ((lam - c2) * lam + c1) * lam - c0;
        double dp = (3.0 * lam - 2.0 * c2) * lam + c1;
        double next;
        if (!(dp > 0.0) || !(pv > 0.0)) break;
        next = lam - pv / dp;
        if (!(next < lam)) break;
        lam = next;
    }
    prod = c0 / lam;
    sum = (c1 - prod) / lam;
    disc = sum * sum - 4.0 * prod;
    lam2 = 0.5 * (sum + sqrt(disc > 0.0 ? disc : 0.0));
    if (!(lam2 > 0.0)) return INFINITY;
    lam3 = prod / lam2;
    if (!(lam3 > 0.0)) return INFINITY;
    return sqrt(lam / lam3);
}

/* Gaussian elimination with partial pivoting; returns 0 on a zero pivot. */
int pd_solve3(const double A_in[9], const double b_in[3], double x[3])
{
    double A[3][3], b[3];
    int i, j, c;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) A[i][j] = A_in[3 * i + j];
    memcpy(b, b_in, sizeof b);
    for (c = 0; c < 3; ++c) {
        int piv = c;
        for (i = c + 1; i < 3; ++i)
            if (fabs(A[i][c]) > fabs(A[piv][c])) piv = i;
        if (A[piv][c] == 0.0) return 0;
        if (piv != c) {
            for (j = 0; j < 3; ++j) {
                double t = A[c][j];
                A[c][j] = A[piv][j];
                A[piv][j] = t;
            }
            {
                double t = b[c];
                b[c] = b[piv];
                b[piv] = t;
            }
        }
        for (i = c + 1; i < 3; ++i) {
            double f = A[i][c] / A[c][c];
            for (j = c; j < 3; ++j) A[i][j] -= f * A[c][j];
            b[i] -= f * b[c];
        }
    }
    for (i = 2; i >= 0; --i) {
        double s = b[i];
        for (j = i + 1; j < 3; ++j) s -= A[i][j] * x[j];
        x[i] = s / A[i][i];
    }
    return 1;
}
