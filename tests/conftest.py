import os

import numpy as np
import pytest
from hypothesis import settings

import mdrflash as m
from mdrflash import paper

# Property tests draw the same examples on every run (a clean clone must pass every time);
# HYPOTHESIS_PROFILE=explore draws new ones (a failure found so is added as a fixed case).
settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))

DX = paper.DX
H_RMS = paper.RMS_HEIGHT


@pytest.fixture(scope="session")
def material():
    """The paper's material (G = 1 MPa, eta0 = 1e4 Pa s), isothermal."""
    return m.Material(shear_modulus=paper.SHEAR_MODULUS, viscosity=paper.VISCOSITY)


@pytest.fixture(scope="session")
def profile07():
    return m.self_affine_profile(2048, DX, H_RMS, 0.7, seed=11)


def profile(n=2048, hurst=0.7, seed=11):
    return m.self_affine_profile(n, DX, H_RMS, hurst, seed=seed)


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def assert_rel(a, b, tol):
    assert np.all(np.abs(np.asarray(a) - np.asarray(b)) <= tol * np.maximum(np.abs(b), 1e-300)), (a, b)
