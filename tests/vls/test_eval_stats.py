"""Wilson score intervals against published values and against their defining equation."""

import math

import pytest
from scipy.optimize import brentq
from scipy.stats import norm

from vls.evaluation.stats import wilson_interval


@pytest.mark.parametrize("k,n,lo,hi", [
    # 4-decimal reference values (e.g. R's prop.test(correct=FALSE), statsmodels' "wilson")
    (0, 10, 0.0, 0.2775), (1, 10, 0.0179, 0.4042), (5, 10, 0.2366, 0.7634),
    (9, 10, 0.5958, 0.9821), (10, 10, 0.7225, 1.0), (47, 50, 0.8378, 0.9794),
])
def test_wilson_golden(k, n, lo, hi):
    assert wilson_interval(k, n) == pytest.approx((lo, hi), abs=6e-5)


@pytest.mark.parametrize("k,n", [(1, 7), (13, 20), (99, 100), (250, 1000)])
def test_wilson_solves_the_score_equation(k, n):
    # the bounds are the p where |k/n - p| = z * sqrt(p (1 - p) / n)
    z, phat = norm.ppf(0.975), k / n

    def f(p):
        return abs(phat - p) - z * math.sqrt(p * (1 - p) / n)

    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(brentq(f, 1e-12, phat), abs=1e-9)
    assert hi == pytest.approx(brentq(f, phat, 1 - 1e-12), abs=1e-9)


def test_wilson_edges():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(3, 3)
    assert hi == 1.0 and lo > 0
    with pytest.raises(ValueError, match="successes <= n"):
        wilson_interval(4, 3)
