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
def quick_results(quick_report):
    """Every script's ``run(quick=True)``, as the quick report ran it (``conftest.quick_report``:
    ``mdrflash report --quick``, one computation shared with tests/test_report.py)."""
    _, _, results = quick_report
    assert list(results) == list(SCRIPTS)
    return results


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


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_fig5_headline_numbers(quick_results, scheme):
    res = quick_results["fig5_mean_temperature"]
    sfx = C.suffix(scheme)
    assert _check(res, "isothermal_eq55" + sfx)["value"] <= 1e-10
    tab = res["tables"]["slopes"]
    cols = tab["columns"]
    mine = [row for row in tab["rows"] if row[0] == scheme]
    slopes = [row[cols.index("slope_full_thermal")] for row in mine]
    assert all(abs(s - 2.0) <= 0.05 for s in slopes), slopes
    assert _check(res, "crossover_prediction" + sfx)["value"] == 1.0
    # rough surfaces lose full contact first (the paper's "lower H at lower velocities")
    rows = {row[cols.index("hurst")]: row for row in mine}
    up_to = [rows[H][cols.index("full_contact_up_to_vbar")] for H in sorted(rows)]
    assert up_to == sorted(up_to)


def test_full_contact_identical_in_both_schemes(quick_results):
    """In full contact the two schemes are one chain: Fig. 5's isothermal mean temperatures
    agree to rounding wherever both are in full contact (1e-12 relative, plus the 1e-12 K
    absolute rounding of temperatures stored in kelvin, as in Fig. 5's own check)."""
    res = quick_results["fig5_mean_temperature"]
    a, b = res["data"]["curves"], res["data"]["curves_continuum"]
    both = a["isothermal_full_contact"] & b["isothermal_full_contact"]
    assert int(both.sum()) > 0
    T0 = paper.T0
    excess = (abs(b["isothermal_dT_mean"] - a["isothermal_dT_mean"]) * T0
              - 1e-12 * abs(a["isothermal_dT_mean"]) * T0).where(both)
    assert float(excess.max()) <= 1e-12


@pytest.mark.parametrize("key", ["ratios", "ratios_continuum"])
def test_full_contact_ratios(quick_results, key):
    res = quick_results["check_full_contact"]
    d = res["data"][key]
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
    """Non-converged solves are counted per point, never dropped; the continuum scheme has
    none on the map (:doc:`/model/continuum`), the paper scheme some (its strong-heating corner)."""
    for name in ("fig4_friction_map", "fig6_flash_map"):
        R = quick_results[name]["parameters"]["sweep"]["surface"]["realisations"]
        for key in ("map", "map_continuum"):
            d = quick_results[name]["data"][key]
            assert np.allclose(d["n_usable"] / R + d["failed_fraction"], 1.0)
        assert float(quick_results[name]["data"]["map"]["failed_fraction"].max()) > 0
        assert float(quick_results[name]["data"]["map_continuum"]["failed_fraction"].max()) == 0
    f4 = quick_results["fig4_friction_map"]
    assert 0 < _finding(f4, "failed_fraction")["value"] < 0.5
    assert _finding(f4, "failed_fraction_continuum")["value"] == 0


FIGURE_SCRIPTS = ("fig4_friction_map", "fig5_mean_temperature", "fig6_flash_map", "fig7_cuts",
                  "fig8_exponents", "check_full_contact", "check_power_models",
                  "check_thermal_friction")


@pytest.mark.parametrize("name", FIGURE_SCRIPTS)
def test_every_number_states_its_scheme(quick_results, name):
    """Figs. 4-8 and the full-contact, power-model and friction checks: every check names its
    scheme, both schemes have checks, and every table has a scheme column holding both."""
    res = quick_results[name]
    tags = [c["label"].split("]")[0] + "]" for c in res["checks"]
            if c["label"].startswith("[")]
    assert len(tags) == len(res["checks"]), [c["label"] for c in res["checks"]]
    assert {"[paper]", "[continuum]"} <= set(tags)
    for key, tab in res["tables"].items():
        assert tab["columns"][0] == "scheme", (name, key)
        assert {row[0] for row in tab["rows"]} == {"paper", "continuum"}, (name, key)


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


# ---------------------------------------------------------------------------------------------
# the continuum, discretisation and coupling sections
# ---------------------------------------------------------------------------------------------

def test_paper_sweep_names_per_scheme():
    """The paper scheme's sweeps keep their names and configurations; the continuum's are
    the same grids under ``..._continuum``."""
    import dataclasses
    for sch in ("paper", "continuum"):
        m = paper.map_sweep(**paper.QUICK_MAP, scheme=sch)
        v, f = paper.cut_sweeps(**paper.QUICK_CUTS, scheme=sch)
        sfx = C.suffix(sch)
        assert (m.name, v.name, f.name) == ("map" + sfx, "vbar_cut" + sfx, "Fbar_cut" + sfx)
        assert m.scheme == v.scheme == f.scheme == sch
    c = paper.map_sweep(**paper.QUICK_MAP, scheme="continuum")
    assert dataclasses.replace(c, scheme="paper", name="map") == paper.map_sweep(**paper.QUICK_MAP)
    assert paper.lambda_star_for(1.0 / 3.0) == pytest.approx(paper.LAMBDA_STAR, rel=1e-14)


def test_continuum_section(quick_results):
    """The continuum's energy identity recomputed from the sweeps the section read (every
    state, relative to max(1, κ)); zero excluded solves and the site equations on the claim's
    sweeps; and a negative control: the paper scheme's map breaks the identity by far more."""
    from validation import check_continuum as CC
    res = quick_results["check_continuum"]
    worst = 0.0
    for cfg in CC.claim_configs(True) + CC.beyond_configs(True):
        ds = C.sweep(cfg)
        ident, kappa, _ = CC.energy_terms(ds, cfg)
        worst = max(worst, float((ident / np.maximum(1.0, kappa)).where(C.usable(ds)).max()))
    e = _check(res, "energy_balance")
    assert worst == pytest.approx(e["value"], rel=1e-12) and worst <= 1e-12
    assert _check(res, "no_excluded_solve")["value"] == 0.0
    assert _check(res, "site_equations")["value"] <= 1e-12
    from validation.fig4_friction_map import map_config
    cfg = map_config(True)
    ds = C.sweep(cfg)
    ident, _, _ = CC.energy_terms(ds, cfg)
    assert float(ident.where(C.usable(ds)).max()) > 1e-2  # the paper scheme: no such identity


def test_richardson_limit_order_and_bounds():
    from validation.check_discretisation import classify, richardson
    r = np.array([2.0, 4.0, 8.0])
    q = 2.0 + 3.0 * r ** -1.5
    lim, unc, order, trend = richardson(*q)
    assert lim == pytest.approx(2.0, rel=1e-13) and order == pytest.approx(1.5, rel=1e-12)
    assert unc == pytest.approx(3.0 * 8 ** -1.5 / 2.0, rel=1e-12) and trend == 0
    lim, unc, order, trend = richardson(1.0, 1.02, 1.01)         # oscillating
    assert lim == 1.01 and unc == pytest.approx(0.02 / 1.01) and np.isnan(order)
    lim, unc, order, trend = richardson(1.0, 2.0, 4.0)           # still growing ∝ r
    assert lim == 4.0 and np.isinf(unc) and trend == 1.0
    lim, unc, order, trend = richardson(5.0, 5.0, 5.0)           # invariant
    assert lim == 5.0 and np.isinf(order)
    code, err = classify(0.5, 4.0, np.inf, 1.0)                   # far below a rising bound
    assert str(code) == "o" and err == pytest.approx(-0.875)
    assert str(classify(8.0, 4.0, np.inf, 1.0)[0]) == "?"         # beyond it: unknown
    assert str(classify(1.03, 1.0, 0.01, 0.0)[0]) == "w"
    assert str(classify(1.10, 1.0, 0.01, 0.0)[0]) == "o"
    assert str(classify(1.045, 1.0, 0.01, 0.0)[0]) == "?"
    assert str(classify(np.nan, 1.0, 0.01, 0.0)[0]) == "x"


def test_threshold_scan():
    from validation.check_discretisation import threshold
    v = np.array([0.01, 0.1, 1.0, 10.0])
    text, x = threshold(list("ooww"), [0.5, 0.1, 0.01, 0.001], v)
    # log-linear crossing of 5 % between (v̄, err) = (0.1, 0.1) and (1, 0.01): v̄ = 10^(log10 2 − 1)
    assert text.startswith("1 ") and x == pytest.approx(10 ** (math.log10(2.0) - 1), rel=1e-12)
    assert threshold(list("wwwo"), [0.0, 0.0, 0.0, 0.2], v)[0] == "none ≤ 10"
    assert threshold(list("wwww"), [0.0] * 4, v) == ("all (≥ 0.01)", 0.01)
    assert threshold(list("o?ww"), [0.5, 0.06, 0.01, 0.0], v)[0].startswith("≤ 1")
    assert threshold(list("owwx"), [0.5, 0.01, 0.01, np.nan], v)[0].startswith("0.1")


def test_discretisation_section(quick_results):
    """The continuum's states, isothermal and thermal (temperatures pointwise), are
    refinement-invariant in all four observables (recomputed from the solves); the paper
    scheme's isothermal μ converges to it (smaller error at every larger r, at the worst
    point) and is closer to it at the largest v̄ than at the smallest at every (H, F̄); its
    thermal flash temperature approaches the continuum's."""
    res = quick_results["check_discretisation"]
    assert _check(res, "continuum_invariance")["value"] <= 1e-8
    solves = res["data"]["solves"]
    cont = solves.sel(scheme="continuum")
    ok = cont["usable"].all("r")
    assert int(ok.sel(solve="thermal").sum()) >= 0.8 * ok.sel(solve="thermal").size
    for name in ("mu", "contact", "dT_mean", "dT_flash"):
        b = cont[name].sel(r=1)
        dev = float(abs(cont[name] / b - 1).where(ok & (b != 0)).max())
        assert dev <= 1e-8, (name, dev)
    ferr = abs(res["data"]["analysis"]["dT_flash_paper_error"].sel(solve="thermal"))
    assert float(ferr.sel(r=8).max()) < float(ferr.sel(r=1).max())
    an = res["data"]["analysis"]
    err = abs(an["mu_paper_error"].sel(solve="isothermal"))
    assert bool((err.sel(r=1).isel(vbar=-1) < err.sel(r=1).isel(vbar=0)).all())
    worst = err.max(("hurst", "vbar", "Fbar")).values
    assert np.all(np.diff(worst) < 0), worst
    H, V, F, Rf, R = (res["parameters"][k] for k in ("hurst", "vbar", "Fbar", "refinements",
                                                     "realisations"))
    assert len(res["tables"]["thresholds"]["rows"]) == 2 * 4 * len(H) * len(F)
    ds = res["data"]["solves"]
    assert ds["mu"].sizes["r"] == len(Rf) == 4 and ds.sizes["realisation"] == R


def test_coupling_section(quick_results):
    """The paper set's Λ row of the coupling study is Fig. 8's fit itself (same sweeps, same
    fit); the smooth-surface exponents do not move with Λ."""
    res = quick_results["check_coupling"]
    f8 = quick_results["fig8_exponents"]
    for sfx in ("", "_continuum"):
        cp = res["data"]["exponents" + sfx]
        lam = [float(x) for x, lb in zip(cp["Lambda"].values, cp["coupling"].values)
               if lb == "paper"][0]
        row = cp.sel(Lambda=lam)
        ref = f8["data"]["exponents" + sfx].sel(hurst=row["hurst"].values)
        for key in ("beta_T", "alpha_T", "beta_N", "alpha_N"):
            np.testing.assert_allclose(row[f"{key}_exponent"].values,
                                       ref[f"{key}_exponent"].values, rtol=1e-12)
        assert _check(res, "smooth_coupling_invariance" + sfx)["passed"]
    best = _finding(res, "beta_T_rough_max")["value"]
    assert best == max(float(cp["beta_T_exponent"].where(cp["hurst"] <= 0).max())
                       for cp in (res["data"]["exponents"], res["data"]["exponents_continuum"]))
