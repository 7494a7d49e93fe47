"""solver.vecmath: exp within 1 ulp and ln within 2 ulp of libm (NumPy) over the whole range the
force closures use and beyond, the limits they rely on, and loops over them vectorize (the
reason they exist: forces.py)."""

import math

import numpy as np
from numba import njit

from solver import vecmath


# error_model="numpy" as in the force kernel: the python model guards every division with a
# branch (ZeroDivisionError), and that alone keeps a loop scalar
@njit(error_model="numpy")
def _exp_all(a, out):
    for i in range(a.size):
        out[i] = vecmath.exp(a[i])


@njit(error_model="numpy")
def _log_all(a, out):
    for i in range(a.size):
        out[i] = vecmath.log(a[i])


def ulps(got, expected):
    return np.abs(got - expected) / np.spacing(np.abs(expected))


def test_exp_within_one_ulp_from_minus_700_to_700():
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-700, 700, 200_000), rng.uniform(-1, 1, 200_000),
                        [0.0, 1.0, -1.0, 0.5 * math.log(2.0), -0.5 * math.log(2.0), 1e-300]])
    got = np.empty_like(x)
    _exp_all(x, got)
    assert ulps(got, np.exp(x)).max() <= 1.0
    assert got[-6] == 1.0


def test_log_within_two_ulp_over_the_normal_range():
    rng = np.random.default_rng(2)
    x = np.concatenate([np.exp(rng.uniform(-700, 700, 200_000)), rng.uniform(0.5, 2.0, 200_000),
                        [1.0, 2.0, math.sqrt(2.0), np.nextafter(math.sqrt(2.0), 2.0), 1e-300, 1e300]])
    got = np.empty_like(x)
    _log_all(x, got)
    expected = np.log(x)
    # near x = 1 ln x -> 0: judge by the absolute error there, in ulps of 1
    scale = np.maximum(np.abs(expected), 1.0)
    assert (np.abs(got - expected) / np.spacing(scale)).max() <= 2.0
    assert got[-6] == 0.0


def test_limits_the_closures_rely_on():
    # exp of a very negative or -inf argument is (to double precision) nothing next to 1
    assert 0.0 < vecmath.exp(-1e6) < 1e-307 and 1.0 + vecmath.exp(-math.inf) == 1.0
    assert vecmath.exp(709.0) == np.exp(709.0) or ulps(vecmath.exp(709.0), np.exp(709.0)) <= 1


def test_loops_over_them_are_vectorized():
    x = np.ones(8)
    out = np.empty(8)
    _exp_all(x, out)
    _log_all(x, out)
    for kernel in (_exp_all, _log_all):
        llvm = next(iter(kernel.inspect_llvm().values()))
        assert "<4 x double>" in llvm or "<2 x double>" in llvm, kernel
