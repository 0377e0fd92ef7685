/* pairs.h — square roots and divides two to an instruction where the CPU
 * has SSE2 (they share the CPU's slowest unit, and the per-pixel pass has
 * a few of each per sample), each lane the scalar IEEE result, so the bytes
 * do not depend on the CPU. The operands are built in registers: two
 * scalar stores read back as one 16-byte load would stall on store
 * forwarding. Owns no state. Must not: fuse, reorder or approximate.
 */
#ifndef SYMRAY_PAIRS_H
#define SYMRAY_PAIRS_H

#include <math.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

/* r0 = sqrt(a0), r1 = sqrt(a1) */
static inline void sqrt2(double a0, double a1, double *r0, double *r1)
{
#ifdef __SSE2__
    double r[2];
    _mm_storeu_pd(r, _mm_sqrt_pd(_mm_set_pd(a1, a0)));
    *r0 = r[0], *r1 = r[1];
#else
    *r0 = sqrt(a0), *r1 = sqrt(a1);
#endif
}

/* q0 = a0 / b0, q1 = a1 / b1 */
static inline void divide2(double a0, double b0, double a1, double b1, double *q0, double *q1)
{
#ifdef __SSE2__
    double q[2];
    _mm_storeu_pd(q, _mm_div_pd(_mm_set_pd(a1, a0), _mm_set_pd(b1, b0)));
    *q0 = q[0], *q1 = q[1];
#else
    *q0 = a0 / b0, *q1 = a1 / b1;
#endif
}

#endif
