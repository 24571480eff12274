"""Shared fixtures: the two arm models, and a clean global state for every test."""

import matplotlib
import numpy as np
import pytest
from hypothesis import settings

from ftcbook.arm.parameters import irb120_distributed, irb120_point_mass

matplotlib.use("Agg")

# Property tests draw the same examples on every run: CI must not fail on a draw nobody saw.
settings.register_profile("book", derandomize=True, deadline=None)
settings.load_profile("book")


@pytest.fixture(params=["point", "distributed"], scope="session")
def arm(request):
    """Both mass models of the thesis's arm."""
    return irb120_point_mass() if request.param == "point" else irb120_distributed()


@pytest.fixture(autouse=True)
def _restore_global_state():
    """Restore numpy's error handling and matplotlib's settings after each test."""
    err = np.geterr()
    rc = matplotlib.rcParams.copy()
    yield
    np.seterr(**err)
    matplotlib.rcParams.update(rc)
    import matplotlib.pyplot as plt

    plt.close("all")
