"""The validation scripts: ``run(quick=True)`` of every script meets its stated checks.

Each script's checks are properties of the model with their own tolerances (exact
identities to rounding, fitted slopes, asymptotics); here we assert that the quick run
passes them, that the result dict follows the contract of ``validation/__init__.py``, and a
few headline numbers directly (v̄² slope within ±0.05, Eq. 55 to 1e-10, collapse to 1e-9).
"""

import math

import numpy as np
import pytest

import validation
from mdrflash import io, paper
from mdrflash.status import Status
from validation import _common as C

SCRIPTS = validation.SCRIPTS


def test_scripts_import_each_other_relatively():
    """The package works under its installed name too: no script imports ``validation.``
    absolutely."""
    import ast
    from pathlib import Path
    for f in Path(validation.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0:
                assert not (node.module or "").startswith("validation"), (f.name, node.module)
            if isinstance(node, ast.Import):
                assert not any(a.name.startswith("validation") for a in node.names), f.name


@pytest.fixture(scope="session")
def quick_results():
    """Every script's ``run(quick=True)``; sweeps shared through the in-memory cache."""
    import importlib
    return {name: importlib.import_module(f"validation.{name}").run(quick=True)
            for name in SCRIPTS}


def _check(res, name):
    return next(c for c in res["checks"] if c["name"] == name)


def _finding(res, name):
    return next(f for f in res["findings"] if f["name"] == name)


@pytest.mark.parametrize("name", SCRIPTS)
def test_quick_run_passes_its_checks(quick_results, name):
    res = quick_results[name]
    assert res["checks"], f"{name} states no checks"
    failed = [(c["name"], c["value"], c["criterion"], c["tolerance"]) for c in res["checks"]
              if not c["passed"]]
    assert failed == [], failed


@pytest.mark.parametrize("name", SCRIPTS)
def test_result_contract(quick_results, name):
    import xarray as xr
    res = quick_results[name]
    assert res["name"] == name and res["quick"] is True
    for key in ("title", "summary", "parameters", "checks", "findings", "tables", "data",
                "states", "fields", "timings"):
        assert key in res, key
    for c in res["checks"]:
        assert set(c) >= {"name", "label", "value", "tolerance", "criterion", "passed", "detail",
                          "digits", "headline", "source"}
        assert isinstance(c["passed"], bool)
        assert isinstance(c["value"], float) and isinstance(c["tolerance"], float)
    names = [c["name"] for c in res["checks"]] + [f["name"] for f in res["findings"]]
    assert len(names) == len(set(names))
    for tab in res["tables"].values():
        assert all(len(row) == len(tab["columns"]) for row in tab["rows"])
    for ds in res["data"].values():
        assert isinstance(ds, xr.Dataset)
    io.dumps(res["parameters"])  # JSON-ready


def test_fig5_headline_numbers(quick_results):
    res = quick_results["fig5_mean_temperature"]
    assert _check(res, "isothermal_eq55")["value"] <= 1e-10
    slopes = [row[3] for row in res["tables"]["slopes"]["rows"]]
    assert all(abs(s - 2.0) <= 0.05 for s in slopes), slopes
    assert _check(res, "crossover_prediction")["value"] == 1.0
    # rough surfaces lose full contact first (the paper's "lower H at lower velocities")
    rows = {row[0]: row for row in res["tables"]["slopes"]["rows"]}
    up_to = [rows[H][1] for H in sorted(rows)]
    assert up_to == sorted(up_to)


def test_full_contact_ratios(quick_results):
    res = quick_results["check_full_contact"]
    d = res["data"]["ratios"]
    full = (d["contact_fraction"] == 1.0) & (d["eq55"] >= 1e-3 * paper.T0)
    dev = abs(d["iso_paper_ratio"] - 1).where(full)
    assert float(dev.max()) <= 1e-10
    # the thermal mean lies inside its own viscosity bracket in full contact
    ft = d["th_paper_full"] == 1.0
    r, lo, hi = d["th_paper_ratio"], d["th_paper_lo"], d["th_paper_hi"]
    slack = 1e-12 + 1e-12 / (d["B"] * paper.T0)
    assert bool(((r >= lo - slack) & (r <= hi + slack)).where(ft, True).all())


def test_collapse_and_fem(quick_results):
    assert _check(quick_results["check_collapse"], "collapse")["value"] <= 1e-9
    fem = quick_results["check_fem_winkler"]
    p1, p5 = _finding(fem, "pe_1pct")["value"], _finding(fem, "pe_5pct")["value"]
    assert 0.005 < p1 < p5 < 0.5  # 1 + 2 Pe/π: 1 % at Pe ≈ 0.016, 5 % at ≈ 0.08
    assert fem["fields"]["disk_pe1_3d"].peclet == 1.0


def test_failures_are_counted(quick_results):
    """Non-converged solves are counted per point, never dropped."""
    for name, key in (("fig4_friction_map", "map"), ("fig6_flash_map", "map")):
        d = quick_results[name]["data"][key]
        R = quick_results[name]["parameters"]["sweep"]["surface"]["realisations"]
        assert np.allclose(d["n_usable"] / R + d["failed_fraction"], 1.0)
        assert float(d["failed_fraction"].max()) > 0  # the strong-heating corner fails
    f4 = quick_results["fig4_friction_map"]
    assert 0 < _finding(f4, "failed_fraction")["value"] < 0.5


def test_thermal_friction_headline(quick_results):
    res = quick_results["check_thermal_friction"]
    drop = _finding(res, "mu_drop_headline")["value"]
    p = res["data"]["points"].sel(vbar=10.0, Fbar=5.0)
    assert drop == pytest.approx(-100 * float(p["mu_change"]), rel=1e-12)
    assert 1.0 < drop < 50.0


def test_monotone_steps_exact():
    import xarray as xr

    from validation.fig4_friction_map import monotone_steps
    v = xr.DataArray([[[1.0, 2.0], [2.0, 2.0], [4.0, 8.0]]], dims=("F", "v", "realisation"))
    ok = xr.ones_like(v, dtype=bool)
    m, worst, n = monotone_steps(v, ok, "v")
    assert n == 2 and worst == pytest.approx(1.5)  # steps: mean(2, 1) = 1.5, mean(2, 4) = 3
    ok[0, 1, 1] = False  # drop realisation 1 at the middle point: pairs with it vanish
    m, worst, n = monotone_steps(v, ok, "v")
    assert worst == pytest.approx(2.0) and m[0, 1] == pytest.approx(2.0)


def test_report_fits_and_figures_share_one_usable_rule():
    """The report's mask (validation), the fits' default mask and mdrflash.status.usable are
    one rule: on a dataset holding every status, each keeps the same solves."""
    import xarray as xr

    from mdrflash.fit import fit_dataset
    from mdrflash.status import USABLE_FORCE_RTOL, usable
    st = np.array([int(s) for s in Status for _ in range(3)], dtype=np.int8)
    res = np.tile([0.0, 0.5 * USABLE_FORCE_RTOL, 2 * USABLE_FORCE_RTOL], len(Status))
    conv = (st == Status.CONVERGED) | (np.isin(st, [1, 5]) & (res == 0.0))
    n = st.size
    dims = ("vbar", "realisation")
    ds = xr.Dataset({"status": (dims, np.tile(st, (2, 1))),
                     "force_residual": (dims, np.tile(res, (2, 1))),
                     "converged": (dims, np.tile(conv, (2, 1))),
                     "y": (dims, np.ones((2, n)))},
                    coords={"vbar": [1.0, 2.0], "realisation": np.arange(n)})
    expected = np.isin(st, [0]) | (np.isin(st, [1, 5]) & (res <= USABLE_FORCE_RTOL))
    np.testing.assert_array_equal(C.usable(ds).values[0], expected)
    np.testing.assert_array_equal(usable(ds["status"], ds["force_residual"]).values[0], expected)
    assert [bool(usable(int(s), r)) for s, r in zip(st, res)] == list(expected)
    # the fits' default mask: y = v̄ on the usable solves, 100 on the others; averaged over
    # the kept realisations, the exponent is exactly 1 only if the mask is the same rule
    ds["y"] = xr.where(C.usable(ds), ds["vbar"], 100.0).transpose(*dims)
    fit = fit_dataset(ds, "y", "vbar", n_boot=0, nan_policy="omit")
    assert abs(float(fit["exponent"]) - 1.0) <= 1e-12
    unmasked = fit_dataset(ds, "y", "vbar", n_boot=0, nan_policy="omit", mask="none")
    assert abs(float(unmasked["exponent"]) - 1.0) > 0.1


def test_fmt():
    assert C.fmt(1.0, 4) == "1.000"
    assert C.fmt(0.0155, 3) == "0.0155"
    assert C.fmt(1.78e-15, 3) == "1.78e-15"
    assert C.fmt(float("nan")) == "nan"
    assert C.fmt(30000.0, 3) == "30000"
    assert C.fmt(7) == "7"


def _tiny_config(name="tiny"):
    return paper.sweep_config(name, (0.7,), (0.1, 1.0), (0.5,), 3, n=256)


def test_sweep_disk_cache(tmp_path):
    cfg = _tiny_config()
    C.clear_cache()
    a = C.sweep(cfg, workdir=tmp_path)
    assert (tmp_path / "tiny.nc").exists()
    C.clear_cache()
    b = C.sweep(cfg, workdir=tmp_path)  # read back, not recomputed
    assert b.attrs["config_hash"] == a.attrs["config_hash"]
    np.testing.assert_array_equal(a["mu"].values, b["mu"].values)
    C.clear_cache()


def test_sweep_fallback_records_exceptions(monkeypatch):
    """A solver exception inside a batch: the sweep is redone per realisation and the solve
    that raised is recorded as failed (status -2), the others are kept."""
    import mdrflash.sweep as sw
    real = sw.solve_chunk

    def flaky(params, r0, r1):
        if params["vbar"] == 1.0 and r0 <= 1 < r1:
            raise ZeroDivisionError("division by zero")
        return real(params, r0, r1)

    monkeypatch.setattr(sw, "solve_chunk", flaky)
    monkeypatch.setattr(sw, "run_sweep", lambda *a, **k: (_ for _ in ()).throw(
        ZeroDivisionError("division by zero")))
    C.clear_cache()
    ds = C.sweep(_tiny_config("flaky"))
    C.clear_cache()
    assert ds.attrs["n_exceptions"] == 1
    bad = ds.sel(hurst=0.7, vbar=1.0, Fbar=0.5, realisation=1)
    assert int(bad["status"]) == Status.EXCEPTION and not bool(bad["converged"])
    assert math.isnan(float(bad["mu"]))
    assert bool(C.failed(ds).sel(hurst=0.7, vbar=1.0, Fbar=0.5, realisation=1))
    ref = real(next(p for _, p in _tiny_config("flaky").points() if p["vbar"] == 0.1), 0, 3)
    np.testing.assert_array_equal(ds["mu"].sel(hurst=0.7, vbar=0.1, Fbar=0.5).values, ref["mu"])


def test_sweep_disk_cache_needs_same_code(tmp_path, monkeypatch):
    """A sweep file written by other solver code is recomputed, not reused."""
    cfg = _tiny_config("coded")
    C.clear_cache()
    C.sweep(cfg, workdir=tmp_path)
    code = tmp_path / "coded.nc.code"
    assert code.read_text() == C.code_fingerprint()
    code.write_text("another solver")
    C.clear_cache()
    calls = []
    import mdrflash.sweep as sw
    real = sw.run_sweep
    monkeypatch.setattr(sw, "run_sweep", lambda *a, **k: calls.append(k) or real(*a, **k))
    C.sweep(cfg, workdir=tmp_path)
    C.clear_cache()
    assert len(calls) == 1 and calls[0]["resume"] is False
    assert code.read_text() == C.code_fingerprint()
