"""One Status enum from the kernels to the outputs, and one rule for which solves count."""

import math

import numpy as np
import pytest

import mdrflash as m
from mdrflash import kernels
from mdrflash.status import FORCE_JUMPS, USABLE_FORCE_RTOL, Status, usable


def test_kernel_codes_are_the_status_values():
    assert (kernels.ST_OK, kernels.ST_JUMP, kernels.ST_MAXIT, kernels.ST_INCONSISTENT,
            kernels.ST_NO_TEMPERATURE, kernels.ST_THERMAL_JUMP) == (
        Status.CONVERGED, Status.FORCE_JUMP, Status.ITERATION_LIMIT,
        Status.INCONSISTENT_CONTACT, Status.NO_TEMPERATURE, Status.THERMAL_FORCE_JUMP)
    assert all(type(c) is int for c in (kernels.ST_OK, kernels.ST_THERMAL_JUMP))


@pytest.mark.parametrize("status, residual, expected", [
    (Status.CONVERGED, 0.0, True), (Status.CONVERGED, None, True),   # displacement control
    (Status.FORCE_JUMP, 0.01, True), (Status.THERMAL_FORCE_JUMP, -USABLE_FORCE_RTOL, True),
    (Status.FORCE_JUMP, 0.06, False), (Status.THERMAL_FORCE_JUMP, math.nan, False),
    (Status.ITERATION_LIMIT, 0.0, False), (Status.INCONSISTENT_CONTACT, 0.0, False),
    (Status.NO_TEMPERATURE, 0.0, False), (Status.EXCEPTION, 0.0, False)])
def test_usable(status, residual, expected):
    assert bool(usable(status, residual)) is expected
    assert bool(usable(int(status), residual)) is expected
    res = np.array([np.nan if residual is None else residual])
    assert bool(usable(np.array([status], dtype=np.int8), res)[0]) is expected


def test_slide_result_carries_the_status_and_says_it_in_words():
    z = m.self_affine_profile(256, 2e-6, 1e-6, 0.7, seed=3)
    mat = m.Material(1e6, 1e4, lambda_star=1e-6)
    r = m.slide(z, 2e-6, mat, vbar=1.0, Fbar=1.0, isothermal=False)
    assert r.status is Status.CONVERGED and r.status == 0 and r.converged
    assert r.status_message == "converged"
    assert r.summary()["status"] == "converged"
    # a failed row: the message names the site
    bad = Status.INCONSISTENT_CONTACT.describe(7)
    assert bad.endswith("(site 7)") and "self-consistent contact state" in bad
    assert Status.FORCE_JUMP.describe(7) == Status.FORCE_JUMP.describe()  # no site there
    assert [s.label for s in FORCE_JUMPS] == ["force_jump", "thermal_force_jump"]
    assert [s for s in Status if s.failed] == [Status.EXCEPTION, Status.ITERATION_LIMIT,
                                               Status.INCONSISTENT_CONTACT,
                                               Status.NO_TEMPERATURE]
