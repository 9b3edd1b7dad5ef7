/*
 * Plain C baseline of gearopt's scalar RK4 inner loop (issue 10): the same
 * tabulated excitation (one row of 8 doubles per half step over one system
 * period), the same right-hand side (paper eq. 10 with the branch-free
 * backlash of eq. 9) and the same RK4 stage expressions in the same order,
 * with the same fused multiply-adds (C99 fma(), one rounding each) and no
 * other contraction (-ffp-contract=off), so it computes the Rust scalar
 * path's states bit for bit. With -mfma the compiler emits the hardware
 * instruction for each fma(); without, each is a call to the C library. No observation, no divergence
 * check: the bare loop, as a lower bound for what a scalar loop costs.
 *
 * Input (written by benches/lanes.rs, little-endian):
 *   u64 rows, u64 steps, f64 h, f64 coefficients[16]
 *     (c11 k11 c13 k13 c22 k22 c23 k23 c33 k33 c31 k31 c32 k32 b1 b2),
 *   f64 y0[6], f64 table[rows][8]
 * Output (stdout): "ns_per_step <best of the repetitions>" and
 * "final <the 6 final states as hex bit patterns>".
 *
 * Build: cc -O2 -ffp-contract=off [-mfma] -o rk4_baseline rk4_baseline.c -lm
 * Run:   ./rk4_baseline TABLE_FILE [REPETITIONS]
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    double c11, k11, c13, k13, c22, k22, c23, k23, c33, k33, c31, k31, c32, k32;
    double b[2];
} coeffs;

static inline double backlash(double q, double b) {
    double m = q > b ? b : q;
    m = m < -b ? -b : m;
    return q - m;
}

static inline void derivative(const coeffs *c, const double *y, const double *ex, double *d) {
    double f1 = backlash(y[0], c->b[0]);
    double f2 = backlash(y[1], c->b[1]);
    d[0] = y[3];
    d[1] = y[4];
    d[2] = y[5];
    d[3] = fma(c->c13, y[5], fma(-c->c11, y[3], fma(-ex[0], f1, fma(c->k13, y[2], ex[2]))));
    d[4] = fma(c->c23, y[5], fma(-c->c22, y[4], fma(-ex[3], f2, fma(c->k23, y[2], ex[5]))));
    d[5] = fma(-c->c33, y[5],
               fma(c->c32, y[4], fma(c->c31, y[3], fma(ex[4], f2, fma(ex[1], f1, -c->k33 * y[2])))));
}

static void run(const coeffs *c, double h, const double *table, uint64_t rows, uint64_t steps,
                double *y) {
    double k1[6], k2[6], k3[6], k4[6], t[6];
    double half_h = 0.5 * h, h6 = h / 6.0;
    uint64_t j = 0;
    for (uint64_t n = 0; n < steps; n++) {
        uint64_t j1 = j + 2;
        if (j1 >= rows) j1 -= rows;
        const double *ex0 = table + 8 * j, *exh = table + 8 * (j + 1), *ex1 = table + 8 * j1;
        derivative(c, y, ex0, k1);
        for (int i = 0; i < 6; i++) t[i] = fma(half_h, k1[i], y[i]);
        derivative(c, t, exh, k2);
        for (int i = 0; i < 6; i++) t[i] = fma(half_h, k2[i], y[i]);
        derivative(c, t, exh, k3);
        for (int i = 0; i < 6; i++) t[i] = fma(h, k3[i], y[i]);
        derivative(c, t, ex1, k4);
        for (int i = 0; i < 6; i++) y[i] = fma(h6, fma(2.0, k2[i] + k3[i], k1[i]) + k4[i], y[i]);
        j = j1;
    }
}

static int read_all(FILE *f, void *p, size_t n) { return fread(p, 1, n, f) == n; }

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s TABLE_FILE [REPETITIONS]\n", argv[0]);
        return 2;
    }
    int reps = argc > 2 ? atoi(argv[2]) : 5;
    if (reps < 1) reps = 1;
    FILE *f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    uint64_t rows, steps;
    double h, cf[16], y0[6];
    if (!read_all(f, &rows, 8) || !read_all(f, &steps, 8) || !read_all(f, &h, 8) ||
        !read_all(f, cf, sizeof cf) || !read_all(f, y0, sizeof y0) || rows < 2 || rows % 2) {
        fprintf(stderr, "%s: bad header\n", argv[1]);
        return 1;
    }
    double *table = malloc(rows * 8 * sizeof(double));
    if (!table || !read_all(f, table, rows * 8 * sizeof(double))) {
        fprintf(stderr, "%s: short table\n", argv[1]);
        return 1;
    }
    fclose(f);
    coeffs c;
    memcpy(&c, cf, sizeof c);
    double best = 1e300, y[6];
    for (int r = 0; r < reps; r++) {
        memcpy(y, y0, sizeof y);
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        run(&c, h, table, rows, steps, y);
        clock_gettime(CLOCK_MONOTONIC, &b);
        double ns = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / (double)steps;
        if (ns < best) best = ns;
    }
    printf("ns_per_step %.3f\nfinal", best);
    for (int i = 0; i < 6; i++) {
        uint64_t bits;
        memcpy(&bits, &y[i], 8);
        printf(" %016llx", (unsigned long long)bits);
    }
    printf("\n");
    free(table);
    return 0;
}
