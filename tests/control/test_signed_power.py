"""Sign-keeping powers equal the real odd roots, and bad exponents are refused."""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ftcbook.control.signed_power import odd_ratio, signed_power


@given(st.floats(-1e3, 1e3), st.sampled_from([(1, 3), (3, 5), (5, 3), (7, 9), (9, 7)]))
def test_signed_power_is_the_real_odd_root(x, pq):
    p, q = pq
    expected = np.cbrt(x) if pq == (1, 3) else np.sign(x) * abs(x) ** (p / q)
    assert np.isclose(signed_power(x, p / q), expected, rtol=1e-12, atol=1e-300)
    # odd symmetry and the root property (x^(p/q))^q = x^p
    assert signed_power(-x, p / q) == -signed_power(x, p / q)
    assert np.isclose(signed_power(signed_power(x, p / q), q / p), x, rtol=1e-9, atol=1e-12)


def test_odd_ratio_accepts_and_refuses():
    assert odd_ratio(5, 3, low=1) == Fraction(5, 3)
    for p, q in [(2, 3), (3, 4), (0, 3), (-3, 5), (3.0, 5)]:
        with pytest.raises(ValueError, match="odd integer"):
            odd_ratio(p, q)
    with pytest.raises(ValueError, match="must exceed 1"):
        odd_ratio(3, 5, low=1)
    with pytest.raises(ValueError, match="below 1"):
        odd_ratio(5, 3, high=1)
    with pytest.raises(ValueError, match="positive finite"):
        signed_power(1.0, -0.5)
