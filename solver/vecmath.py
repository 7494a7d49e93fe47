"""exp and ln that LLVM can vectorize, for the per-bead force closures (forces.py).

numba lowers ``math.exp`` and ``math.log`` to calls into libm, and a loop with a call in it
stays scalar; SVML, which would give vector versions, is not usable with the pip build of
llvmlite ("LLVM SVML Patched: False"). These two are plain arithmetic and bit moves, so a loop
over a contiguous array of arguments becomes AVX2 code. Accuracy against libm, measured over
4e5 arguments (tests/test_vecmath_exp_log.py): exp within 1 ulp, ln within 2 ulp.

* ``exp(x)``: x = k ln 2 + r with |r| <= ln 2 / 2 (Cody & Waite's two-part ln 2), e^r from its
  Taylor series to r^13 (truncation < 4e-18 relative), times 2^k built in the exponent field.
  The series' tail is summed by Estrin's scheme, not Horner's: a loop over exp was bound by
  the latency of Horner's 26 dependent operations (docs/performance.md).
  Arguments are clamped to [-708, 709]: below, the result is 3.3e-308 instead of an underflow
  to 0 (x = -inf gives 3.3e-308 too); above, it would overflow anyway.
* ``log(x)`` for normal x > 0: x = m 2^e with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s) with
  s = (m - 1)/(m + 1), |s| <= 0.172, the series to s^21 (truncation < 1e-17), by Estrin's
  scheme (2.4 -> 2.0 ns per value). x = 0 gives -1023 ln 2 (not -inf); callers that need the
  limit of ln 0 handle it themselves.

numba's cache does not follow this module into the kernels that inline it: after an edit here,
clear solver/__pycache__, or the force kernel may keep running the old code from its cache.

The caller must be compiled with ``error_model="numpy"``: under numba's default "python" model
the division in ``log`` is guarded by a branch (ZeroDivisionError) and the loop stays scalar.
Neither converts between float and int: AVX2 has no such vector instruction for 64-bit
integers, and one scalarized conversion keeps the whole loop scalar. The exponent goes in and
out through the float 2^52 + n, whose low mantissa bits hold the integer n.
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["exp", "log"]

LN2_HIGH = 6.93147180369123816490e-01  # ln 2 to 32 bits: k LN2_HIGH is exact for |k| < 2^20
LN2_LOW = 1.90821492927058770002e-10  # ln 2 - LN2_HIGH
INVERSE_LN2 = 1.0 / math.log(2.0)
SQRT2 = math.sqrt(2.0)
TWO_POW_52 = 4503599627370496.0
EXPONENT_BIAS = 1023.0
MANTISSA_MASK = 0x000FFFFFFFFFFFFF
EXPONENT_OF_ONE = 0x3FF0000000000000
BITS_OF_TWO_POW_52 = 0x4330000000000000
# coefficients, highest power first: e^r = sum r^k / k!, k = 13..0 (each 1/k! the correctly
# rounded reciprocal of k!, an integer below 2^53 and so exact in a double);
# (atanh(s)/s - 1)/z = sum z^(k-1) / (2k + 1), k = 10..1
EXP_TAYLOR = tuple(1.0 / math.factorial(k) for k in range(13, -1, -1))
ATANH_SERIES = tuple(1.0 / (2 * k + 1) for k in range(10, 0, -1))


@intrinsic
def _bits_as_float(typingctx, bits):
    """The int64's 64 bits read as a float64 (no conversion)."""
    if bits != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@intrinsic
def _float_as_bits(typingctx, x):
    """The float64's 64 bits read as an int64 (no conversion)."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@njit(cache=True, inline="always")
def _exp_taylor_estrin(r):
    """sum_{k=0}^{13} r^k / k! as 1 + r (1 + r t), the tail t = sum_{k=2}^{13} r^(k-2) / k! by
    Estrin's scheme (pairs c_2i + c_2i+1 r combined with r^2, r^4 and r^8): a dependency chain
    of about 10 products and sums instead of Horner's 26, whose latency bound a vectorized
    loop over exp (3.6 ns per value). The two last steps stay Horner's, so that the rounding
    of the tail is scaled by r^2 <= 0.12 and the result stays within 1 ulp."""
    c = EXP_TAYLOR  # highest power first: c[13 - k] = 1/k!
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    q0 = c[11] + c[10] * r  # 1/2! + r/3!
    q1 = c[9] + c[8] * r
    q2 = c[7] + c[6] * r
    q3 = c[5] + c[4] * r
    q4 = c[3] + c[2] * r
    q5 = c[1] + c[0] * r  # 1/12! + r/13!
    tail = ((q0 + q1 * r2) + (q2 + q3 * r2) * r4) + (q4 + q5 * r2) * r8
    return c[13] + r * (c[12] + r * tail)


@njit(cache=True, inline="always")
def _atanh_series_estrin(z):
    """sum_{k=1}^{10} z^(k-1) / (2k + 1) by Estrin's scheme (see _exp_taylor_estrin)."""
    c = ATANH_SERIES  # highest power first: c[10 - k] = 1/(2k + 1)
    z2 = z * z
    z4 = z2 * z2
    z8 = z4 * z4
    q0 = c[9] + c[8] * z
    q1 = c[7] + c[6] * z
    q2 = c[5] + c[4] * z
    q3 = c[3] + c[2] * z
    q4 = c[1] + c[0] * z
    low = (q0 + q1 * z2) + (q2 + q3 * z2) * z4
    return low + q4 * z8


@njit(cache=True, inline="always")
def exp(x):
    """e^x for float64 x, within 1 ulp of libm; x below -708 gives 3.3e-308."""
    x = min(max(x, -708.0), 709.0)
    k = math.floor(x * INVERSE_LN2 + 0.5)
    r = (x - k * LN2_HIGH) - k * LN2_LOW
    p = _exp_taylor_estrin(r)
    # 2^k: k + 1023 sits in the low bits of 2^52 + k + 1023; shifted by 52 it is the
    # exponent field of 2^k (the bits of 2^52 itself shift out)
    return p * _bits_as_float(_float_as_bits(k + (EXPONENT_BIAS + TWO_POW_52)) << 52)


@njit(cache=True, inline="always")
def log(x):
    """ln x for normal float64 x > 0, within 2 ulp of libm (x = 0 gives -709.09)."""
    bits = _float_as_bits(x)
    biased = (bits >> 52) & 0x7FF
    # the exponent as a float: 2^52 + biased, less 2^52 and the bias
    e = _bits_as_float(biased | BITS_OF_TWO_POW_52) - (TWO_POW_52 + EXPONENT_BIAS)
    m = _bits_as_float((bits & MANTISSA_MASK) | EXPONENT_OF_ONE)  # in [1, 2)
    high = m > SQRT2
    m = m * 0.5 if high else m
    e = e + 1.0 if high else e
    s = (m - 1.0) / (m + 1.0)
    z = s * s
    # ln m = 2 atanh(s) = 2 s (1 + z/3 + z^2/5 + ... + z^10/21) = 2 s + 2 s z p
    p = _atanh_series_estrin(z)
    return e * LN2_HIGH + (2.0 * s + (2.0 * s * z * p + e * LN2_LOW))
