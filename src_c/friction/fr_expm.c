/* exp(t A) by scaling and squaring with the [13/13] Pade approximant (see fr_expm.h). */
#include "fr_expm.h"

#include <math.h>
#include <string.h>

#define N_MAX FR_EXPM_MAX

/* C = A B for n x n row-major matrices (C distinct from A and B). */
static void mat_mul(int n, const double *A, const double *B, double *C) {
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            double s = 0.0;
            for (int k = 0; k < n; ++k) s += A[i * n + k] * B[k * n + j];
            C[i * n + j] = s;
        }
}

/* Solves P X = Q for X (n x n, row-major) by Gaussian elimination with partial pivoting; P and Q are
 * overwritten (Q becomes X). Returns 1 if P is singular. */
static int solve(int n, double *P, double *Q) {
    for (int col = 0; col < n; ++col) {
        int piv = col;
        for (int r = col + 1; r < n; ++r)
            if (fabs(P[r * n + col]) > fabs(P[piv * n + col])) piv = r;
        if (!(fabs(P[piv * n + col]) > 0.0)) return 1;
        if (piv != col)
            for (int j = 0; j < n; ++j) {
                double tp = P[col * n + j], tq = Q[col * n + j];
                P[col * n + j] = P[piv * n + j];
                Q[col * n + j] = Q[piv * n + j];
                P[piv * n + j] = tp;
                Q[piv * n + j] = tq;
            }
        for (int r = col + 1; r < n; ++r) {
            const double f = P[r * n + col] / P[col * n + col];
            if (f == 0.0) continue;
            for (int j = col; j < n; ++j) P[r * n + j] -= f * P[col * n + j];
            for (int j = 0; j < n; ++j) Q[r * n + j] -= f * Q[col * n + j];
        }
    }
    for (int col = n - 1; col >= 0; --col)
        for (int j = 0; j < n; ++j) {
            double s = Q[col * n + j];
            for (int k = col + 1; k < n; ++k) s -= P[col * n + k] * Q[k * n + j];
            Q[col * n + j] = s / P[col * n + col];
        }
    return 0;
}

int fr_expm(int n, const double *A, double t, double *E) {
    /* coefficients of the [13/13] Pade approximant of exp (Higham 2005, Table 10.4) */
    static const double b[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                 1187353796428800.0,  129060195264000.0,   10559470521600.0,
                                 670442572800.0,      33522128640.0,       1323241920.0,
                                 40840800.0,          960960.0,            16380.0,
                                 182.0,               1.0};
    const double theta13 = 5.371920351148152;
    if (n < 1 || n > N_MAX) return 1;
    double X[N_MAX * N_MAX], X2[N_MAX * N_MAX], X4[N_MAX * N_MAX], X6[N_MAX * N_MAX];
    double U[N_MAX * N_MAX], V[N_MAX * N_MAX], T[N_MAX * N_MAX], W[N_MAX * N_MAX];
    double norm = 0.0;
    for (int j = 0; j < n; ++j) {
        double col = 0.0;
        for (int i = 0; i < n; ++i) col += fabs(t * A[i * n + j]);
        if (col > norm) norm = col;
    }
    if (!isfinite(norm)) return 1;
    int s = 0;
    if (norm > theta13) s = (int)ceil(log2(norm / theta13));
    const double scale = ldexp(t, -s);
    for (int i = 0; i < n * n; ++i) X[i] = scale * A[i];
    mat_mul(n, X, X, X2);
    mat_mul(n, X2, X2, X4);
    mat_mul(n, X4, X2, X6);
    /* U = X [X6 (b13 X6 + b11 X4 + b9 X2) + b7 X6 + b5 X4 + b3 X2 + b1 I]
     * V =    X6 (b12 X6 + b10 X4 + b8 X2) + b6 X6 + b4 X4 + b2 X2 + b0 I */
    for (int i = 0; i < n * n; ++i) T[i] = b[13] * X6[i] + b[11] * X4[i] + b[9] * X2[i];
    mat_mul(n, X6, T, W);
    for (int i = 0; i < n * n; ++i) W[i] += b[7] * X6[i] + b[5] * X4[i] + b[3] * X2[i];
    for (int i = 0; i < n; ++i) W[i * n + i] += b[1];
    mat_mul(n, X, W, U);
    for (int i = 0; i < n * n; ++i) T[i] = b[12] * X6[i] + b[10] * X4[i] + b[8] * X2[i];
    mat_mul(n, X6, T, V);
    for (int i = 0; i < n * n; ++i) V[i] += b[6] * X6[i] + b[4] * X4[i] + b[2] * X2[i];
    for (int i = 0; i < n; ++i) V[i * n + i] += b[0];
    /* (V - U) R = (V + U) */
    for (int i = 0; i < n * n; ++i) {
        T[i] = V[i] - U[i];
        W[i] = V[i] + U[i];
    }
    if (solve(n, T, W)) return 1;
    for (int k = 0; k < s; ++k) { /* R^(2^s) */
        mat_mul(n, W, W, T);
        memcpy(W, T, sizeof(double) * (size_t)(n * n));
    }
    memcpy(E, W, sizeof(double) * (size_t)(n * n));
    return 0;
}
