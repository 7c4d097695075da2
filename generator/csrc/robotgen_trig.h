/* sin and cos inlined into the generated functions (written into each generated C file by
 * generator/emit.py, which replaces the functions' calls of sin and cos by these).
 *
 * Why: a call of libm's sin or cos makes the compiler keep every live value in memory across
 * the call (all floating-point registers are caller-saved) and hides the call's arithmetic
 * from the scheduler. Inlined, the sine and cosine of one angle share their range reduction,
 * their two polynomials are evaluated as one vector of two, and they interleave with the
 * arithmetic around them. `python bench/emitted.py` compares it natively with the same C
 * compiled with -DROBOTGEN_TRIG_LIBM (with the batch below): panda's functions 7-56 % faster,
 * a 2-joint chain's (8-20 ns a call) 1-42 %.
 *
 * How: x = k pi/2 + r with |r| <= pi/4, k rounded to nearest (Cody and Waite: pi/2 in three
 * parts, the first two of at most 33 significant bits, so that k times each is exact for
 * |k| < 2^20); sin r and cos r by the minimax polynomials of fdlibm's k_sin.c and k_cos.c
 * (Sun Microsystems, 1993; their published coefficients, evaluated by Estrin's scheme, whose
 * three levels of dependent multiply-adds shorten the latency of Horner's five; as accurate on
 * tests/test_trig.py's measures); the quadrant k mod 4 picks and signs
 * the result without a branch. Beyond |x| = 1e5 (or for infinities and NaN) libm's sin and cos
 * take over. Within 2 ulp of glibc's results (tests/test_trig.py measures it); one difference:
 * sin(-0) is +0 (keeping the sign needs a select per sine, which slowed panda's J).
 *
 * robotgen_sincos does the same for an array of angles, four per vector: emit.py calls it once at
 * the entry of each function of at most 4,000 operations for the angles that are its inputs.
 *
 * The reduction needs IEEE double arithmetic evaluated as written. Where that is not promised,
 * robotgen_sin and robotgen_cos are libm's sin and cos (as with -DROBOTGEN_TRIG_LIBM): under
 * -ffast-math or -fassociative-math (which reassociate the reduction), MSVC's /fp:fast, excess
 * precision (FLT_EVAL_METHOD 2 or -1: x87), and C89 (no inline functions, no int64_t).
 */
#ifndef ROBOTGEN_TRIG_H
#define ROBOTGEN_TRIG_H
#include <float.h>
#include <math.h>

/* FLT_EVAL_METHOD 0, 1 and 16 (ISO/IEC TS 18661-3, which GCC reports on CPUs with half-precision
 * arithmetic) all evaluate double operations in double; 2 (x87) and -1 do not. */
#if (defined(__cplusplus) || (defined(__STDC_VERSION__) && __STDC_VERSION__ >= 199901L)) && \
    defined(FLT_EVAL_METHOD) && \
    (FLT_EVAL_METHOD == 0 || FLT_EVAL_METHOD == 1 || FLT_EVAL_METHOD == 16) && \
    !defined(__FAST_MATH__) && !defined(__ASSOCIATIVE_MATH__) && !defined(_M_FP_FAST) && \
    !defined(ROBOTGEN_TRIG_LIBM)
#define ROBOTGEN_TRIG_INLINE 1
#include <stdint.h>
#include <string.h>
#if defined(__GNUC__) || defined(__clang__)
#define ROBOTGEN_UNUSED __attribute__((unused))   /* a file may batch every sine it has */
#else
#define ROBOTGEN_UNUSED
#endif

/* The reduction: 2/pi, the shifter that rounds to an integer, pi/2 in three parts; beyond
 * ROBOTGEN_FAR libm takes over. fdlibm's S1..S6 (k_sin.c) and C1..C6 (k_cos.c). */
#define ROBOTGEN_INV_PIO2 6.36619772367581382433e-01
#define ROBOTGEN_SHIFTER 6755399441055744.0
#define ROBOTGEN_P1 1.57079632673412561417e+00
#define ROBOTGEN_P2 6.07710050630396597660e-11
#define ROBOTGEN_P3 2.02226624879595063154e-21
/* Not 8e5, where k times pi/2's three parts is still exact: near multiples of pi/2 the reduced
 * angle is tiny and the third part's own rounding error, times k, shows in it. Below 1e5
 * (|k| < 63,662) the doubles nearest to k pi/2 and their neighbours stay within 2 ulp of glibc
 * (tests/test_trig.py); at k = 409,102 one sine was 3 ulp off (with fused multiply-adds). */
#define ROBOTGEN_FAR 1.0e5
#define ROBOTGEN_S1 -1.66666666666666324348e-01
#define ROBOTGEN_S2 8.33333333332248946124e-03
#define ROBOTGEN_S3 -1.98412698298579493134e-04
#define ROBOTGEN_S4 2.75573137070700676789e-06
#define ROBOTGEN_S5 -2.50507602534068634195e-08
#define ROBOTGEN_S6 1.58969099521155010221e-10
#define ROBOTGEN_C1 4.16666666666666019037e-02
#define ROBOTGEN_C2 -1.38888888888741095749e-03
#define ROBOTGEN_C3 2.48015872894767294178e-05
#define ROBOTGEN_C4 -2.75573143513906633035e-07
#define ROBOTGEN_C5 2.08757232129817482790e-09
#define ROBOTGEN_C6 -1.13596475577881948265e-11

/* The sine (lane 0) and cosine (lane 1) polynomials in z = r^2, evaluated together: one vector
 * of two doubles where the compiler has them (GCC and Clang compiling C), else (C++, other
 * compilers, or ROBOTGEN_TRIG_SCALAR defined) one after the other. */
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__cplusplus) && !defined(ROBOTGEN_TRIG_SCALAR)
typedef double robotgen_pair __attribute__((vector_size(16)));
#define ROBOTGEN_PAIR(a, b) ((robotgen_pair){a, b})
#define ROBOTGEN_SPLAT(z) ((robotgen_pair){z, z})
#define ROBOTGEN_LANE(p, i) ((p)[i])
#else
typedef struct { double v[2]; } robotgen_pair;
static inline robotgen_pair robotgen_pair_of(double a, double b) { robotgen_pair p; p.v[0] = a; p.v[1] = b; return p; }
static inline robotgen_pair robotgen_fma_pair(robotgen_pair z, robotgen_pair a, robotgen_pair b) {
  return robotgen_pair_of(a.v[0] + z.v[0] * b.v[0], a.v[1] + z.v[1] * b.v[1]);
}
#define ROBOTGEN_PAIR(a, b) robotgen_pair_of(a, b)
#define ROBOTGEN_SPLAT(z) robotgen_pair_of(z, z)
#define ROBOTGEN_LANE(p, i) ((p).v[i])
#endif

ROBOTGEN_UNUSED static inline double robotgen_trig(double x, int shift) {
  /* the sine's and the cosine's coefficients, lane by lane */
  const robotgen_pair K1 = ROBOTGEN_PAIR(ROBOTGEN_S1, ROBOTGEN_C1), K2 = ROBOTGEN_PAIR(ROBOTGEN_S2, ROBOTGEN_C2),
                      K3 = ROBOTGEN_PAIR(ROBOTGEN_S3, ROBOTGEN_C3), K4 = ROBOTGEN_PAIR(ROBOTGEN_S4, ROBOTGEN_C4),
                      K5 = ROBOTGEN_PAIR(ROBOTGEN_S5, ROBOTGEN_C5), K6 = ROBOTGEN_PAIR(ROBOTGEN_S6, ROBOTGEN_C6);
  double k, r, z, z2, s, c, hz, v, out;
  robotgen_pair zz, zz2, p;
  int64_t q;
  uint64_t sb, cb, pick, sign;
  k = (x * ROBOTGEN_INV_PIO2 + ROBOTGEN_SHIFTER) - ROBOTGEN_SHIFTER;   /* round to nearest */
  r = ((x - k * ROBOTGEN_P1) - k * ROBOTGEN_P2) - k * ROBOTGEN_P3;
  z = r * r;
  z2 = z * z;
  zz = ROBOTGEN_SPLAT(z);
  zz2 = ROBOTGEN_SPLAT(z2);
  /* Estrin's scheme: three levels of dependent multiply-adds where Horner's takes five */
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__cplusplus) && !defined(ROBOTGEN_TRIG_SCALAR)
  p = (K1 + zz * K2) + zz2 * ((K3 + zz * K4) + zz2 * (K5 + zz * K6));
#else
  p = robotgen_fma_pair(zz2, robotgen_fma_pair(zz, K1, K2),
                        robotgen_fma_pair(zz2, robotgen_fma_pair(zz, K3, K4), robotgen_fma_pair(zz, K5, K6)));
#endif
  s = r + z * r * ROBOTGEN_LANE(p, 0);
  hz = 0.5 * z;
  v = 1.0 - hz;
  c = v + (((1.0 - v) - hz) + z2 * ROBOTGEN_LANE(p, 1));
  q = (int64_t)(fabs(x) < ROBOTGEN_FAR ? k : 0.0) + shift;    /* in range for the conversion */
  pick = (uint64_t)0 - (uint64_t)(q & 1);
  sign = (uint64_t)(q & 2) << 62;
  memcpy(&sb, &s, sizeof sb);
  memcpy(&cb, &c, sizeof cb);
  sb = ((sb & ~pick) | (cb & pick)) ^ sign;
  memcpy(&out, &sb, sizeof out);
  return out;
}

ROBOTGEN_UNUSED static inline double robotgen_sin(double x) {
  double y = robotgen_trig(x, 0);
  return fabs(x) < ROBOTGEN_FAR ? y : sin(x);
}

ROBOTGEN_UNUSED static inline double robotgen_cos(double x) {
  double y = robotgen_trig(x, 1);
  return fabs(x) < ROBOTGEN_FAR ? y : cos(x);
}

/* robotgen_sincos(x, n, c, s): c[i] = cos x[i] and s[i] = sin x[i] for i < n, the same
 * arithmetic as robotgen_sin and robotgen_cos but four angles per vector (GCC and Clang compiling
 * C: generic vectors of four doubles, which the compiler maps to AVX or to pairs of SSE
 * registers), each angle's sine and cosine polynomials two separate vectors. emit.py calls it
 * once at the entry of a function for the angles that are its inputs, so that the functions'
 * sines and cosines of the joint angles cost a quarter of the instructions of one angle at a
 * time. The quadrant k mod 4 is read from the low bits of x 2/pi + SHIFTER (whose last bits hold
 * k), so no conversion to an integer is needed. c and s must not overlap x (the far path reads x
 * after the results are stored). */
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__cplusplus) && !defined(ROBOTGEN_TRIG_SCALAR)
#define ROBOTGEN_TRIG_BATCH 4
typedef double robotgen_quad __attribute__((vector_size(32)));
typedef uint64_t robotgen_quad_bits __attribute__((vector_size(32)));
typedef int64_t robotgen_quad_mask __attribute__((vector_size(32)));

/* libm's results for the angles beyond |x| = 1e5 (and infinities and NaN): out of line */
__attribute__((noinline, cold)) static void robotgen_sincos_far(const double *x, int n, double *c, double *s) {
  int i;
  for (i = 0; i < n; ++i)
    if (!(fabs(x[i]) < ROBOTGEN_FAR)) {
      s[i] = sin(x[i]);
      c[i] = cos(x[i]);
    }
}

/* the cosines and sines of x[0], ..., x[n - 1] (n at most 4; the lanes beyond hold zeros) into
 * c and s */
__attribute__((always_inline)) static inline void robotgen_sincos4(const double *x, int n, double *c, double *s) {
  robotgen_quad X = {x[0], n > 1 ? x[1] : 0.0, n > 2 ? x[2] : 0.0, n > 3 ? x[3] : 0.0};
  robotgen_quad t, k, r, z, z2, ps, pc, S, C, hz, v, ax;
  robotgen_quad_bits q, pick, sb, cb, one = {1, 1, 1, 1}, two = {2, 2, 2, 2};
  robotgen_quad_mask near;
  int i;
  t = X * ROBOTGEN_INV_PIO2 + ROBOTGEN_SHIFTER;
  k = t - ROBOTGEN_SHIFTER;
  r = ((X - k * ROBOTGEN_P1) - k * ROBOTGEN_P2) - k * ROBOTGEN_P3;
  z = r * r;
  z2 = z * z;
  ps = (ROBOTGEN_S1 + z * ROBOTGEN_S2) + z2 * ((ROBOTGEN_S3 + z * ROBOTGEN_S4) + z2 * (ROBOTGEN_S5 + z * ROBOTGEN_S6));
  pc = (ROBOTGEN_C1 + z * ROBOTGEN_C2) + z2 * ((ROBOTGEN_C3 + z * ROBOTGEN_C4) + z2 * (ROBOTGEN_C5 + z * ROBOTGEN_C6));
  S = r + z * r * ps;
  hz = 0.5 * z;
  v = 1.0 - hz;
  C = v + (((1.0 - v) - hz) + z2 * pc);
  memcpy(&q, &t, sizeof q);
  memcpy(&sb, &S, sizeof sb);
  memcpy(&cb, &C, sizeof cb);
  pick = (sb ^ cb) & -(q & one);              /* odd quadrants swap the sine and the cosine */
  sb ^= pick;
  cb ^= pick;
  sb ^= (q & two) << 62;
  cb ^= ((q + one) & two) << 62;
  memcpy(&S, &sb, sizeof S);
  memcpy(&C, &cb, sizeof C);
  for (i = 0; i < n; ++i) {
    s[i] = S[i];
    c[i] = C[i];
  }
  memcpy(&q, &X, sizeof q);
  q &= 0x7fffffffffffffffULL;                 /* |x| */
  memcpy(&ax, &q, sizeof ax);
  near = ax < ROBOTGEN_FAR;                   /* all ones where the reduction holds */
#if defined(__AVX__)
  /* one vmovmskpd; the lanes' reads would take about ten instructions */
  if (__builtin_expect(__builtin_ia32_movmskpd256((robotgen_quad)near) != 15, 0)) robotgen_sincos_far(x, n, c, s);
#else
  if (__builtin_expect(!(near[0] & near[1] & near[2] & near[3]), 0)) robotgen_sincos_far(x, n, c, s);
#endif
}

__attribute__((always_inline)) static inline void robotgen_sincos(const double *x, int n, double *c, double *s) {
  int i;
  for (i = 0; i + 4 <= n; i += 4)
    robotgen_sincos4(x + i, 4, c + i, s + i);
  if (i < n) robotgen_sincos4(x + i, n - i, c + i, s + i);
}
#else
#define ROBOTGEN_TRIG_BATCH 1
static inline void robotgen_sincos(const double *x, int n, double *c, double *s) {
  int i;
  for (i = 0; i < n; ++i) {
    c[i] = robotgen_cos(x[i]);
    s[i] = robotgen_sin(x[i]);
  }
}
#endif
#else
#define ROBOTGEN_TRIG_INLINE 0
#define ROBOTGEN_TRIG_BATCH 0
#define robotgen_sin sin
#define robotgen_cos cos
/* a macro, so that C89 (no inline functions) has no unused static function */
#define robotgen_sincos(x, n, c, s) do { int robotgen_i; for (robotgen_i = 0; robotgen_i < (n); ++robotgen_i) { \
    (c)[robotgen_i] = cos((x)[robotgen_i]); (s)[robotgen_i] = sin((x)[robotgen_i]); } } while (0)
#endif

/* What emit.py writes: robotgen_sincos on casadi_real arrays. casadi_real is double unless the
 * generated files are compiled with it defined otherwise; then each angle takes libm's calls
 * (the test is a constant that the compiler folds away). The (void) reads keep an array whose
 * sines a function never uses from a "set but not used" warning. */
#define ROBOTGEN_SINCOS(x, n, c, s) do { \
    if (sizeof *(x) == sizeof(double)) { \
      robotgen_sincos((const double *)(x), (n), (double *)(c), (double *)(s)); \
    } else { \
      int robotgen_j; \
      for (robotgen_j = 0; robotgen_j < (n); ++robotgen_j) { \
        (c)[robotgen_j] = cos((x)[robotgen_j]); (s)[robotgen_j] = sin((x)[robotgen_j]); } \
    } \
    (void)(c); (void)(s); } while (0)
#endif
