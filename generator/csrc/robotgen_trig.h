/* sin and cos inlined into the generated functions (written into each generated C file by
 * generator/emit.py, which replaces the functions' calls of sin and cos by these).
 *
 * Why: a call of libm's sin or cos makes the compiler keep every live value in memory across
 * the call (all floating-point registers are caller-saved) and hides the call's arithmetic
 * from the scheduler. Inlined, the sine and cosine of one angle share their range reduction
 * and polynomials, and interleave with the arithmetic around them; the generated functions
 * become 4-10 % faster (bench/run.py, natively).
 *
 * How: x = k pi/2 + r with |r| <= pi/4, k rounded to nearest (Cody and Waite: pi/2 in three
 * parts, the first two of at most 33 significant bits, so that k times each is exact for
 * |k| < 2^20); sin r and cos r by the minimax polynomials of fdlibm's k_sin.c and k_cos.c
 * (Sun Microsystems, 1993; their published coefficients); the quadrant k mod 4 picks and signs
 * the result without a branch. Beyond |x| = 8e5 (or for infinities and NaN) libm's sin and cos
 * take over. Within 2 ulp of glibc's results (tests/test_trig.py measures it).
 */
#ifndef ROBOTGEN_TRIG_H
#define ROBOTGEN_TRIG_H
#include <math.h>
#include <stdint.h>
#include <string.h>

static inline double robotgen_trig(double x, int shift) {
  const double INV_PIO2 = 6.36619772367581382433e-01, SHIFTER = 6755399441055744.0,
               P1 = 1.57079632673412561417e+00, P2 = 6.07710050630396597660e-11,
               P3 = 2.02226624879595063154e-21;
  const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
               S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
               S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  const double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
               C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
               C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  double k, r, z, w, s, c, hz, v, out;
  int64_t q;
  uint64_t sb, cb, pick, sign;
#ifdef __FAST_MATH__
  k = rint(x * INV_PIO2);            /* -ffast-math may fold the shifter's sum and difference */
#else
  k = (x * INV_PIO2 + SHIFTER) - SHIFTER;   /* round to nearest, without a libm call */
#endif
  r = ((x - k * P1) - k * P2) - k * P3;
  z = r * r;
  w = z * z;
  s = r + z * r * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
  hz = 0.5 * z;
  v = 1.0 - hz;
  c = v + (((1.0 - v) - hz) + z * (z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6))));
  q = (int64_t)(fabs(x) < 8.0e5 ? k : 0.0) + shift;    /* in range for the conversion */
  pick = (uint64_t)0 - (uint64_t)(q & 1);
  sign = (uint64_t)(q & 2) << 62;
  memcpy(&sb, &s, sizeof sb);
  memcpy(&cb, &c, sizeof cb);
  sb = ((sb & ~pick) | (cb & pick)) ^ sign;
  memcpy(&out, &sb, sizeof out);
  return out;
}

static inline double robotgen_sin(double x) {
  double y = robotgen_trig(x, 0);
  return fabs(x) < 8.0e5 ? y : sin(x);
}

static inline double robotgen_cos(double x) {
  double y = robotgen_trig(x, 1);
  return fabs(x) < 8.0e5 ? y : cos(x);
}
#endif
