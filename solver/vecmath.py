"""exp and ln that LLVM can vectorize, for the per-bead force closures (forces.py).

numba lowers ``math.exp`` and ``math.log`` to calls into libm, and a loop with a call in it
stays scalar; SVML, which would give vector versions, is not usable with the pip build of
llvmlite ("LLVM SVML Patched: False"). These two are plain arithmetic and bit moves, so a loop
over a contiguous array of arguments becomes AVX2 code. Accuracy against libm, measured over
4e5 arguments (tests/test_vecmath_exp_log.py): exp within 1 ulp, ln within 2 ulp.

* ``exp(x)``: x = k ln 2 + r with |r| <= ln 2 / 2 (Cody & Waite's two-part ln 2), e^r from its
  Taylor series to r^13 (truncation < 4e-18 relative), times 2^k built in the exponent field.
  Arguments are clamped to [-708, 709]: below, the result is 3.3e-308 instead of an underflow
  to 0 (x = -inf gives 3.3e-308 too); above, it would overflow anyway.
* ``log(x)`` for normal x > 0: x = m 2^e with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s) with
  s = (m - 1)/(m + 1), |s| <= 0.172, the series to s^21 (truncation < 1e-17). x = 0 gives
  -1023 ln 2 (not -inf); callers that need the limit of ln 0 handle it themselves.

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
# coefficients, highest power first: e^r = sum r^k / k!, k = 13..0 (all 14 exact doubles'
# reciprocals of integers below 2^53); (atanh(s)/s - 1)/z = sum z^(k-1) / (2k + 1), k = 10..1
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
def _horner(x, coefficients):
    """sum c_i x^(n-i) for the tuple c of n + 1 coefficients, highest power first."""
    p = coefficients[0]
    for i in range(1, len(coefficients)):
        p = p * x + coefficients[i]
    return p


@njit(cache=True, inline="always")
def exp(x):
    """e^x for float64 x, within 1 ulp of libm; x below -708 gives 3.3e-308."""
    x = min(max(x, -708.0), 709.0)
    k = math.floor(x * INVERSE_LN2 + 0.5)
    r = (x - k * LN2_HIGH) - k * LN2_LOW
    p = _horner(r, EXP_TAYLOR)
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
    p = _horner(z, ATANH_SERIES)
    return e * LN2_HIGH + (2.0 * s + (2.0 * s * z * p + e * LN2_LOW))
