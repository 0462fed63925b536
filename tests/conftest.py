import os

import numpy as np
import pytest
from hypothesis import settings

import mdrflash as m
from mdrflash import paper

# Property tests draw the same examples on every run (a clean clone must pass every time);
# HYPOTHESIS_PROFILE=explore draws new ones (a failure found so is added as a fixed case).
# Neither has Hypothesis' per-example deadline: a test must not depend on the machine's load.
settings.register_profile("deterministic", derandomize=True, database=None, deadline=None)
settings.register_profile("explore", derandomize=False, deadline=None)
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


# ---------------------------------------------------------------------------------------------
# The quick validation report, built once per test session
# ---------------------------------------------------------------------------------------------

#: test files that read the quick report: they run in one pytest-xdist worker (see
#: pytest_collection_modifyitems), so the report (every validation script's quick run, about
#: a third of the suite's work) is computed once
QUICK_REPORT_FILES = ("test_report.py", "test_validation.py")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """``--dist loadgroup`` as ``loadfile``: each test file is a group of its own, except the
    files of :data:`QUICK_REPORT_FILES`, which share one group (and so one worker and one
    :func:`quick_report`)."""
    # in an xdist worker ``dist`` reads "no" and ``loadgroup`` says how the run distributes
    if not (getattr(config.option, "loadgroup", False)
            or getattr(config.option, "dist", None) == "loadgroup"):
        return  # without pytest-xdist (-p no:xdist) or another distribution mode
    for item in items:
        path = item.path
        group = "quick-report" if path.name in QUICK_REPORT_FILES else str(
            path.relative_to(config.rootpath))
        item.add_marker(pytest.mark.xdist_group(group))


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory):
    """``mdrflash report --quick --out DIR`` run through the command line, once per session.

    Returns ``(DIR, exit_code, results)``; ``results`` are the scripts' result dicts as
    ``build_report`` returned them to the command (recorded on the way, not recomputed), so
    the tests of ``run(quick=True)`` read the very numbers the report printed."""
    from mdrflash.cli import main, report_provider
    report = report_provider()
    real, seen = report.build_report, []

    def recording(*args, **kwargs):
        res = real(*args, **kwargs)
        seen.append(res)
        return res

    out = tmp_path_factory.mktemp("report") / "quick"
    report.build_report = recording
    try:
        code = main(["report", "--quick", "--out", str(out)])
    finally:
        report.build_report = real
    assert len(seen) == 1, "mdrflash report did not call build_report once"
    return out, code, seen[0]["results"]
