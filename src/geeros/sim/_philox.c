/* The noise streams of _philox.h exported for Python (geeros.sim.noise): the test oracle
   (the Python step engine) draws the very numbers the compiled engine draws. */
#include <stdint.h>

#include "_philox.h"

/* out[4 * j + i]: word i of philox((ctr0 + j, ctr1, ctr2, ctr3), key), j < blocks. */
void geeros_philox_blocks(const uint64_t *ctr, const uint64_t *key, int64_t blocks,
                          uint64_t *out) {
    for (int64_t j = 0; j < blocks; ++j) {
        const uint64_t c[4] = {ctr[0] + (uint64_t)j, ctr[1], ctr[2], ctr[3]};
        geeros_philox4x64(c, key, out + 4 * j);
    }
}

/* out (n, ticks, 3): ticks k0 .. k0 + ticks - 1 of robots ids[0..n). */
void geeros_noise_ticks(uint64_t seed, const uint64_t *ids, int64_t n, int64_t k0,
                        int64_t ticks, double *out) {
    for (int64_t r = 0; r < n; ++r)
        for (int64_t k = 0; k < ticks; ++k)
            geeros_noise_tick(seed, ids[r], (uint64_t)(k0 + k), out + 3 * (r * ticks + k));
}

/* out (n, 4): the robots' constants. */
void geeros_noise_constants_of(uint64_t seed, const uint64_t *ids, int64_t n, double *out) {
    for (int64_t r = 0; r < n; ++r) geeros_noise_constants(seed, ids[r], out + 4 * r);
}
