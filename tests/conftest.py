import numpy as np
import pytest

import mmg


def pytest_sessionstart(session):
    """The simulation kernel compiled before the first test where it is not cached yet (a fresh machine, CI): its two
    halves side by side in two processes, as a first ``mmguq report`` does (about 55 s against 80-90 s when the first
    test to simulate compiles them one after the other); a cached kernel is only looked up."""
    from mmg.simulation.numba_backend import prepare_kernel

    prepare_kernel()


@pytest.fixture(scope="session")
def l7():
    return mmg.load_ship("kvlcc2-l7")


@pytest.fixture(scope="session")
def symmetric_l7(l7):
    """The L7 ship with port/starboard-symmetric coefficients (equal gamma_R and C2 on both sides)."""
    c = l7.coefficients.to_dict()
    coef = l7.coefficients.replace(gamma_R_plus=c["gamma_R_minus"], C2_plus=c["C2_minus"])
    return l7.with_coefficients(coef, "symmetric")


def rng(seed=0):
    return np.random.default_rng(seed)
