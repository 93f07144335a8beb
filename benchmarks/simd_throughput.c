/* Multiply throughput in doubles per second, scalar against 128-bit and 256-bit vectors, for benchmarks/bench_sim.py.
 *
 * What bounds the batch kernel's gain over a scalar loop is not the width of
 * a register but how many doubles the core multiplies per cycle: some cores
 * (AMD Zen 1) execute each 256-bit instruction as two 128-bit halves, so four
 * lanes buy no more than two. Twelve independent chains of multiplies keep
 * every pipe busy (the latency is hidden); the loop is the same for each width.
 * Prints three numbers, Gflop/s for scalar, 128-bit and 256-bit multiplies,
 * the median of five rounds each.
 * Build: cc -O2 -mavx -o simd_throughput simd_throughput.c
 */
#include <immintrin.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define ROUNDS 5
#define N 100000000L

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static int ascending(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Twelve chains: at a latency of 3-4 cycles and two multiply pipes, eight would already saturate them. */
#define TWELVE(op) op(0) op(1) op(2) op(3) op(4) op(5) op(6) op(7) op(8) op(9) op(10) op(11)

static double scalar_seconds(double m, double *sink) {
#define DECLARE(k) double a##k = 1.0 + k;
#define STEP(k) a##k *= m;
#define SUM(k) + a##k
    TWELVE(DECLARE)
    double t = now();
    for (long i = 0; i < N; i++) {
        TWELVE(STEP)
        __asm__ volatile("" : "+x"(a0), "+x"(a1), "+x"(a2), "+x"(a3), "+x"(a4), "+x"(a5), "+x"(a6), "+x"(a7),
                         "+x"(a8), "+x"(a9), "+x"(a10), "+x"(a11)); /* keeps the compiler from vectorizing */
    }
    t = now() - t;
    *sink += 0.0 TWELVE(SUM);
    return t;
#undef DECLARE
#undef STEP
#undef SUM
}

/* One vector width: twelve chains of VTYPE multiplies by SET1(m), the chains' lines named after NAME. */
#define VECTOR_SECONDS(NAME, VTYPE, SET1)                                                   \
    static double NAME(double m, double *sink) {                                                     \
        VTYPE f = SET1(m);                                                                           \
        TWELVE(DECLARE_##NAME)                                                                       \
        double t = now();                                                                            \
        for (long i = 0; i < N; i++) {                                                               \
            TWELVE(STEP_##NAME)                                                                      \
        }                                                                                            \
        t = now() - t;                                                                               \
        *sink += 0.0 TWELVE(SUM_##NAME);                                                             \
        return t;                                                                                    \
    }
#define DECLARE_xmm_seconds(k) __m128d a##k = _mm_set1_pd(1.0 + k);
#define STEP_xmm_seconds(k) a##k = _mm_mul_pd(a##k, f);
#define SUM_xmm_seconds(k) + _mm_cvtsd_f64(a##k)
#define DECLARE_ymm_seconds(k) __m256d a##k = _mm256_set1_pd(1.0 + k);
#define STEP_ymm_seconds(k) a##k = _mm256_mul_pd(a##k, f);
#define SUM_ymm_seconds(k) + _mm256_cvtsd_f64(a##k)
VECTOR_SECONDS(xmm_seconds, __m128d, _mm_set1_pd)
VECTOR_SECONDS(ymm_seconds, __m256d, _mm256_set1_pd)

int main(int argc, char **argv) {
    double m = argc > 1 ? atof(argv[1]) : 0.9999999, sink = 0.0; /* a factor the compiler cannot know */
    double seconds[3][ROUNDS];
    for (int r = 0; r < ROUNDS; r++) {
        seconds[0][r] = scalar_seconds(m, &sink);
        seconds[1][r] = xmm_seconds(m, &sink);
        seconds[2][r] = ymm_seconds(m, &sink);
    }
    const double doubles[3] = {1.0, 2.0, 4.0};
    for (int w = 0; w < 3; w++) {
        qsort(seconds[w], ROUNDS, sizeof(double), ascending);
        printf("%s%.3f", w ? " " : "", N * 12 * doubles[w] / seconds[w][ROUNDS / 2] / 1e9);
    }
    printf("\n");
    return sink == 42.0; /* uses the results, so the loops are kept */
}
