/* The benchmark job as a plain single-threaded C loop, for benchmarks/bench_sim.py.
 *
 * N runs of the exercise (one arm as plant and model, kp = 25, kd = 10, circle
 * centre (1, 1), radius 0.5 m, omega 1 rad/s: simulate_batch's defaults),
 * classical RK4 with a fixed step, the operational-space controller at every
 * stage; the C library's sin and cos, the circle's angle rotated between
 * stages as rrarm does. Reads from stdin: l1 l2 r1 r2 m1 m2 iz1 iz2 g, then
 * N steps h, then N pairs of initial angles; writes to stdout the N final
 * states (q1 q2 q1' q2') and, on stderr, the seconds spent in the loop.
 * Build: cc -O2 -o c_loop c_loop.c -lm
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double L1, L2;
static const double KP = 25.0, KD = 10.0, CX = 1.0, CY = 1.0, RADIUS = 0.5, OMEGA = 1.0;
static double alpha, beta, delta, g1, g2;

static void derivatives(double ca, double sa, const double *y, double *dy) {
    double q1 = y[0], q2 = y[1], w1 = y[2], w2 = y[3];
    double s1 = sin(q1), c1 = cos(q1), s2 = sin(q2), c2 = cos(q2), s12 = sin(q1 + q2), c12 = cos(q1 + q2);
    double rw = RADIUS * OMEGA, w12 = w1 + w2;
    double j11 = -L1 * s1 - L2 * s12, j12 = -L2 * s12, j21 = L1 * c1 + L2 * c12, j22 = L2 * c12;
    double jdx = (-L1 * c1 * w1 - L2 * c12 * w12) * w1 + (-L2 * c12 * w12) * w2;
    double jdy = (-L1 * s1 * w1 - L2 * s12 * w12) * w1 + (-L2 * s12 * w12) * w2;
    double a1 = -rw * OMEGA * ca + KD * (-rw * sa - (j11 * w1 + j12 * w2)) + KP * (CX + RADIUS * ca - (L1 * c1 + L2 * c12)) - jdx;
    double a2 = -rw * OMEGA * sa + KD * (rw * ca - (j21 * w1 + j22 * w2)) + KP * (CY + RADIUS * sa - (L1 * s1 + L2 * s12)) - jdy;
    double det = j11 * j22 - j12 * j21;
    double v1 = (j22 * a1 - j12 * a2) / det, v2 = (j11 * a2 - j21 * a1) / det;
    double h = -beta * s2, b11 = alpha + 2.0 * beta * c2, b12 = delta + beta * c2, n2 = g2 * c12;
    double tau1 = b11 * v1 + b12 * v2 + h * (2.0 * w1 * w2 + w2 * w2) + g1 * c1 + n2;
    double tau2 = b12 * v1 + delta * v2 - h * w1 * w1 + n2;
    double rhs1 = tau1 - (h * (2.0 * w1 * w2 + w2 * w2) + g1 * c1 + n2), rhs2 = tau2 - (-h * w1 * w1 + n2);
    double detb = b11 * delta - b12 * b12;
    dy[0] = w1;
    dy[1] = w2;
    dy[2] = (delta * rhs1 - b12 * rhs2) / detb;
    dy[3] = (b11 * rhs2 - b12 * rhs1) / detb;
}

int main(void) {
    long n, steps;
    double h, r1, r2, m1, m2, iz1, iz2, g;
    if (scanf("%lf %lf %lf %lf %lf %lf %lf %lf %lf", &L1, &L2, &r1, &r2, &m1, &m2, &iz1, &iz2, &g) != 9 ||
        scanf("%ld %ld %lf", &n, &steps, &h) != 3 || n <= 0 || steps <= 0 || !(h > 0)) {
        fprintf(stderr, "c_loop: expected 'l1 l2 r1 r2 m1 m2 iz1 iz2 g', 'N steps h', N pairs of angles on stdin\n");
        return 2;
    }
    alpha = iz1 + iz2 + m1 * r1 * r1 + m2 * (L1 * L1 + r2 * r2);
    beta = m2 * L1 * r2;
    delta = iz2 + m2 * r2 * r2;
    g1 = (m1 * r1 + m2 * L1) * g;
    g2 = m2 * r2 * g;
    double *state = malloc(sizeof(double) * 4 * n);
    for (long r = 0; r < n; r++) {
        if (scanf("%lf %lf", &state[4 * r], &state[4 * r + 1]) != 2) {
            fprintf(stderr, "c_loop: run %ld has no initial angles\n", r);
            return 2;
        }
        state[4 * r + 2] = state[4 * r + 3] = 0.0;
    }
    double ch = cos(0.5 * h * OMEGA), sh = sin(0.5 * h * OMEGA);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long r = 0; r < n; r++) {
        double *y = &state[4 * r], k1[4], k2[4], k3[4], k4[4], z[4];
        for (long k = 0; k < steps; k++) {
            double ang = OMEGA * (k * h), ca0 = cos(ang), sa0 = sin(ang);
            double ca1 = ca0 * ch - sa0 * sh, sa1 = sa0 * ch + ca0 * sh;
            double ca2 = ca1 * ch - sa1 * sh, sa2 = sa1 * ch + ca1 * sh;
            derivatives(ca0, sa0, y, k1);
            for (int i = 0; i < 4; i++) z[i] = y[i] + 0.5 * h * k1[i];
            derivatives(ca1, sa1, z, k2);
            for (int i = 0; i < 4; i++) z[i] = y[i] + 0.5 * h * k2[i];
            derivatives(ca1, sa1, z, k3);
            for (int i = 0; i < 4; i++) z[i] = y[i] + h * k3[i];
            derivatives(ca2, sa2, z, k4);
            for (int i = 0; i < 4; i++) y[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    for (long r = 0; r < n; r++)
        printf("%.17g %.17g %.17g %.17g\n", state[4 * r], state[4 * r + 1], state[4 * r + 2], state[4 * r + 3]);
    fprintf(stderr, "%.6f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));
    free(state);
    return 0;
}
