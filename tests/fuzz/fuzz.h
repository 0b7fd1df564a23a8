/* Common part of the libFuzzer targets (tests/fuzz/fuzz_*.c).
 *
 * Each target defines LLVMFuzzerTestOneInput. Built two ways:
 *  - `make fuzz`: clang -fsanitize=fuzzer,address,undefined (libFuzzer main);
 *  - `make test`: gcc with tests/fuzz/replay.c as main, replaying every file of
 *    tests/fuzz/corpus/<target>/ and tests/fuzz/regress/<target>/.
 * Both builds use the small capacities FUZZ_CAPS of the Makefile so that one
 * execution stays well under a millisecond.
 *
 * FZ_CHECK is the oracle: an invariant that does not hold aborts (a crash for
 * libFuzzer, a failure for the replay). The harnesses may use malloc: they are
 * test code, not flight code (exact-size buffers let ASan see one byte too far). */
#ifndef HDA_FUZZ_H
#define HDA_FUZZ_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_CHECK(c) \
    do { \
        if (!(c)) { \
            fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, #c); \
            abort(); \
        } \
    } while (0)

/* Byte reader over the input: reads past the end give zeros. */
typedef struct fz {
    const uint8_t *p;
    size_t n, off;
} fz_t;

static inline void fz_init(fz_t *z, const uint8_t *p, size_t n)
{
    z->p = p;
    z->n = n;
    z->off = 0;
}
static inline size_t fz_left(const fz_t *z) { return z->n - z->off; }
static inline uint8_t fz_u8(fz_t *z) { return (z->off < z->n) ? z->p[z->off++] : 0u; }
static inline uint16_t fz_u16(fz_t *z)
{
    uint16_t v = fz_u8(z);
    return (uint16_t)((v << 8) | fz_u8(z));
}
static inline uint32_t fz_u32(fz_t *z)
{
    uint32_t v = fz_u16(z);
    return (v << 16) | fz_u16(z);
}
static inline uint64_t fz_u64(fz_t *z)
{
    uint64_t v = fz_u32(z);
    return (v << 32) | fz_u32(z);
}
static inline double fz_raw_f64(fz_t *z)
{
    uint64_t u = fz_u64(z);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}
/* n bytes (fewer at the end of the input) */
static inline const uint8_t *fz_bytes(fz_t *z, size_t *n)
{
    const uint8_t *p = z->p + z->off;
    if (*n > fz_left(z)) {
        *n = fz_left(z);
    }
    z->off += *n;
    return p;
}

/* A double near a nominal value, or a special one: one selector byte
 * (+ 8 raw bytes for 255). Keeps most inputs plausible, reaches every edge. */
static inline double fz_f64(fz_t *z, double nominal)
{
    uint8_t s = fz_u8(z);
    static const double special[] = { 0.0, -0.0, -1.0, 1.0, 1e-300, -1e-300, 1e300, -1e300, 4.9e-324 };
    if (s < 192u) {
        return nominal * ((double)s / 64.0); /* 0 .. 3x nominal, 1x at 64 */
    }
    if (s < 192u + sizeof special / sizeof special[0]) {
        return special[s - 192u];
    }
    switch (s) {
    case 240: return (double)NAN;
    case 241: return (double)INFINITY;
    case 242: return -(double)INFINITY;
    case 243: return -nominal;
    case 244: return nominal * (1.0 + 1e-12);
    case 245: return nominal * (1.0 - 1e-12);
    case 246: return nominal * 1e6;
    case 247: return nominal * 1e-6;
    case 255: return fz_raw_f64(z);
    default: return nominal;
    }
}

/* An unsigned value near a nominal one, or an edge. */
static inline uint32_t fz_u32v(fz_t *z, uint32_t nominal, uint32_t cap)
{
    uint8_t s = fz_u8(z);
    if (s < 128u) {
        return nominal;
    }
    switch (s & 15u) {
    case 0: return 0u;
    case 1: return 1u;
    case 2: return cap;
    case 3: return cap + 1u;
    case 4: return UINT32_MAX;
    case 5: return nominal + 1u;
    case 6: return nominal - 1u;
    case 7: return 2u;
    case 8: return fz_u32(z);
    default: return (uint32_t)(s & 15u) * nominal / 8u;
    }
}

#endif
