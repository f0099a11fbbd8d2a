/* Philox4x64-10 (Salmon, Moraes, Dror, Shaw, "Parallel random numbers: as easy as 1, 2, 3",
   SC 2011), the counter-based generator NumPy ships as numpy.random.Philox, and the
   noise streams of geeros built on it.

   One stream per robot: key = (seed, robot id); block j of a stream is
   philox(counter = (j, domain, 0, 0), key), four 64-bit words. Domain 1, block 0: the
   robot's constants; domain 0, block k: tick k. A robot's numbers are therefore a pure
   function of (seed, robot id, tick), whatever the batch, chunk, thread or scheduler.

   Normal transform (Box-Muller, documented in geeros.sim.noise):
     u1 = ((w0 >> 11) + 1) 2^-53 in (0, 1],  u2 = (w1 >> 11) 2^-53 in [0, 1),
     r = sqrt(-2 log u1),  z0 = r cos(2 pi u2),  z1 = r sin(2 pi u2).
   A tick's block gives z_acc, z_gyro (w0, w1) and the jitter's uniform
   u = (w2 >> 11) 2^-53 in [0, 1); w3 is unused. The constants' block gives four normals
   (w0, w1) and (w2, w3). Compiled with -ffp-contract=off, so the arithmetic is the
   written one wherever this header is compiled. */
#ifndef GEEROS_PHILOX_H
#define GEEROS_PHILOX_H

#include <math.h>
#include <stdint.h>

#define GEEROS_PHILOX_M0 0xD2E7470EE14C6C93ULL
#define GEEROS_PHILOX_M1 0xCA5A826395121157ULL
#define GEEROS_PHILOX_W0 0x9E3779B97F4A7C15ULL
#define GEEROS_PHILOX_W1 0xBB67AE8584CAA73BULL
#define GEEROS_TWO_PI 6.283185307179586
#define GEEROS_2P_53 (1.0 / 9007199254740992.0)

/* High and low 64-bit words of a * b. */
static inline void geeros_mulhilo64(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo) {
#if defined(__SIZEOF_INT128__)
    const unsigned __int128 p = (unsigned __int128)a * b;
    *hi = (uint64_t)(p >> 64);
    *lo = (uint64_t)p;
#else
    /* portable: four 32 x 32 products */
    const uint64_t a0 = a & 0xFFFFFFFFULL, a1 = a >> 32, b0 = b & 0xFFFFFFFFULL, b1 = b >> 32;
    const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    const uint64_t mid = (p00 >> 32) + (p01 & 0xFFFFFFFFULL) + (p10 & 0xFFFFFFFFULL);
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
    *lo = a * b;
#endif
}

/* out = philox4x64_10(ctr, key) */
static inline void geeros_philox4x64(const uint64_t ctr[4], const uint64_t key[2],
                                     uint64_t out[4]) {
    uint64_t c0 = ctr[0], c1 = ctr[1], c2 = ctr[2], c3 = ctr[3];
    uint64_t k0 = key[0], k1 = key[1];
    for (int round = 0; round < 10; ++round) {
        uint64_t hi0, lo0, hi1, lo1;
        geeros_mulhilo64(GEEROS_PHILOX_M0, c0, &hi0, &lo0);
        geeros_mulhilo64(GEEROS_PHILOX_M1, c2, &hi1, &lo1);
        c0 = hi1 ^ c1 ^ k0;
        c1 = lo1;
        c2 = hi0 ^ c3 ^ k1;
        c3 = lo0;
        k0 += GEEROS_PHILOX_W0;
        k1 += GEEROS_PHILOX_W1;
    }
    out[0] = c0, out[1] = c1, out[2] = c2, out[3] = c3;
}

/* Box-Muller of two words (see above). */
static inline void geeros_box_muller(uint64_t w0, uint64_t w1, double *z0, double *z1) {
    const double u1 = (double)((w0 >> 11) + 1) * GEEROS_2P_53;
    const double u2 = (double)(w1 >> 11) * GEEROS_2P_53;
    const double r = sqrt(-2.0 * log(u1));
    const double a = GEEROS_TWO_PI * u2;
    *z0 = r * cos(a);
    *z1 = r * sin(a);
}

/* Tick k of stream (seed, id): z_acc, z_gyro, jitter uniform. */
static inline void geeros_noise_tick(uint64_t seed, uint64_t id, uint64_t k, double z[3]) {
    const uint64_t ctr[4] = {k, 0, 0, 0}, key[2] = {seed, id};
    uint64_t w[4];
    geeros_philox4x64(ctr, key, w);
    geeros_box_muller(w[0], w[1], &z[0], &z[1]);
    z[2] = (double)(w[2] >> 11) * GEEROS_2P_53;
}

/* The robot's four constants (accelerometer offset, gyro bias, IMU and A-Star phases). */
static inline void geeros_noise_constants(uint64_t seed, uint64_t id, double z[4]) {
    const uint64_t ctr[4] = {0, 1, 0, 0}, key[2] = {seed, id};
    uint64_t w[4];
    geeros_philox4x64(ctr, key, w);
    geeros_box_muller(w[0], w[1], &z[0], &z[1]);
    geeros_box_muller(w[2], w[3], &z[2], &z[3]);
}

#endif
