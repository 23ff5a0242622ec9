"""exp(−q) and (sin x, cos x) for numba loops that LLVM can vectorize.

``math.exp``, ``math.sin`` and ``math.cos`` in a numba loop are calls into libm, one element at
a time, and they keep the loop from being vectorized; the filter's kernels spend most of their
time in them.  These are the textbook implementations (Cody & Waite's argument reduction,
Muller, *Elementary Functions*, ch. 11; the sine and cosine kernels of fdlibm, the C library
of FreeBSD and musl), in plain IEEE adds, multiplies and integer ops:

* :func:`exp_neg`: −q = k·ln 2 + r with k = round(−q / ln 2), |r| ≤ ln 2 / 2; exp(r) by its
  Taylor polynomial to degree 13 (truncation error < 5·10⁻¹⁸); 2ᵏ written into a double's
  exponent field.
* :func:`sincos`: x = n·π/2 + r with |r| ≤ π/4 (π/2 in three parts, each n·part exact); fdlibm's
  minimax polynomials for sin r and cos r; the quadrant n mod 4 picks and signs them.

Measured against libm (``tests/runtime/test_localization_vector_math.py``): exp_neg within
2 ulp on [0, 700]; sin and cos within 2·10⁻¹⁶ absolute on [−1000, 1000].  The result is the
same on every CPU and vector width as long as the caller is not compiled with ``fastmath``
(which would let LLVM fuse or reorder the operations, and cancel the rounding tricks below).
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from plumbing.kernel_cache import njit


@intrinsic
def _f64_bits(typingctx, x):
    """The 64 bits of a double as an int64 (a bitcast, no conversion)."""
    if not isinstance(x, types.Float):
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _bits_f64(typingctx, x):
    """The double whose 64 bits are the int64 ``x``."""
    if not isinstance(x, types.Integer):
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


# x + 1.5·2⁵² rounds x to an integer held in the low mantissa bits (round to nearest, |x| < 2⁵¹)
SHIFTER = 6755399441055744.0
SHIFTER_BITS = 0x4338000000000000

INV_LN2 = 1.0 / math.log(2.0)
LN2_HI = 6.93147180369123816490e-01  # fdlibm's split of ln 2: k·LN2_HI is exact for |k| < 2²⁰
LN2_LO = 1.90821492927058770002e-10
_C = [1.0 / math.factorial(k) for k in range(14)]
C2, C3, C4, C5, C6, C7, C8, C9, C10, C11, C12, C13 = _C[2:]
EXP_NEG_MAX = 700.0  # 2ᵏ stays a normal double


@njit(cache=True, inline="always")
def exp_neg(q):
    """exp(−q) for 0 ≤ q ≤ :data:`EXP_NEG_MAX`, within 2 ulp of libm (see the module doc)."""
    x = -q
    kf = x * INV_LN2 + SHIFTER
    kd = kf - SHIFTER  # round(x / ln 2), exactly
    r = (x - kd * LN2_HI) - kd * LN2_LO
    # the Taylor polynomial of exp(r) by Estrin's scheme: a shallow tree of independent
    # products instead of Horner's chain of 13, so consecutive loop iterations overlap
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    b0 = (1.0 + r) + (C2 + C3 * r) * r2
    b1 = (C4 + C5 * r) + (C6 + C7 * r) * r2
    b2 = (C8 + C9 * r) + (C10 + C11 * r) * r2
    p = (b0 + b1 * r4) + (b2 + (C12 + C13 * r) * r4) * r8
    k = _f64_bits(kf) - SHIFTER_BITS
    return p * _bits_f64((k + 1023) << 52)


TWO_OVER_PI = 2.0 / math.pi
# fdlibm's π/2 in three 33-bit parts: n·PIO2_k is exact for |n| < 2²⁰
PIO2_1 = 1.57079632673412561417e00
PIO2_2 = 6.07710050630396597660e-11
PIO2_3 = 2.02226624871116645580e-21
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
K1, K2, K3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
K4, K5, K6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
SINCOS_MAX = 1000.0  # |x| the reduction is checked for (tests); callers fall back to libm beyond


@njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) for |x| ≤ :data:`SINCOS_MAX` (see the module doc)."""
    nf = x * TWO_OVER_PI + SHIFTER
    nd = nf - SHIFTER  # round(x / (π/2)), exactly
    r = ((x - nd * PIO2_1) - nd * PIO2_2) - nd * PIO2_3
    z = r * r
    # fdlibm __kernel_sin and __kernel_cos (with no tail: r is a single double)
    sr = r + (z * r) * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))))
    cz = z * (K1 + z * (K2 + z * (K3 + z * (K4 + z * (K5 + z * K6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    cr = w + (((1.0 - w) - hz) + z * cz)
    n = _f64_bits(nf) - SHIFTER_BITS
    # quadrant n mod 4: 0 (s, c), 1 (c, −s), 2 (−s, −c), 3 (−c, s)
    odd = (n & 1) != 0
    s = cr if odd else sr
    c = sr if odd else cr
    s = -s if (n & 2) != 0 else s
    c = -c if ((n + 1) & 2) != 0 else c
    return s, c
