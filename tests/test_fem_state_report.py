"""validation/check_fem_state.py: the report's section "Flash temperatures against the 3D
half-space", on a reduced configuration of the same code path (the full quick run is covered
by tests/test_validation.py, which runs every registered script), and, slow, the quick run's
headline numbers."""

import numpy as np
import pytest

from validation import check_fem_state as V


@pytest.fixture(scope="module")
def mini():
    """Two states (both schemes), two Pe of the hottest contact, two velocities of the rubber table."""
    mp = pytest.MonkeyPatch()
    mp.setattr(V, "STATES", {True: [("paper", 0.7, 1.0), ("continuum", 0.0, 1.0)]})
    mp.setattr(V, "PECLETS", {True: (0.01, 1.0)})
    mp.setattr(V, "PE0_CONTACTS", 1)
    mp.setattr(V, "RUBBER_V0", (1e-3, 1.0))
    mp.setattr(V, "RUBBER_REALISATIONS", {True: 1})
    try:
        yield V.run(quick=True)
    finally:
        mp.undo()


def col(res, table, name):
    t = res["tables"][table]
    i = t["columns"].index(name)
    return np.array([r[i] for r in t["rows"]])


def test_contract_and_checks(mini, tmp_path):
    assert {"name", "title", "summary", "parameters", "checks", "findings", "tables", "data", "states", "fields",
            "timings"} <= set(mini)
    assert all(c["passed"] for c in mini["checks"]), [c for c in mini["checks"] if not c["passed"]]
    for tab in mini["tables"].values():
        assert all(len(row) == len(tab["columns"]) for row in tab["rows"])
    assert mini["fields"]["hottest_contact_pe1_3d"].method == "3d"
    figs = V.plot(mini, tmp_path)
    assert len(figs) == 1 and (tmp_path / "check_fem_state.png").stat().st_size > 10000


def test_contact_ratios_follow_the_physics(mini):
    pe = col(mini, "contacts", "peclet").astype(float)
    assert set(np.round(pe[col(mini, "contacts", "contact") >= 0], 12)) >= {0.01, 1.0}  # the hottest contacts
    w = col(mini, "contacts", "fem_over_winkler_mean").astype(float)
    p = col(mini, "contacts", "fem_over_peclet_mean").astype(float)
    # the streaming half-space removes more heat than the Winkler chain assumes: FEM below Winkler at Pe = 1,
    # by far more than the FEM's mesh error; at Pe = 0.01 both agree within 1 %
    assert np.all(w[pe == 1.0] < 0.8) and np.all(np.abs(w[pe == 0.01] - 1) < 0.01)
    # the re-solved Péclet-aware chain follows the FEM mean (issue target 5 %)
    signed = col(mini, "contacts", "factor_rule") == "signed"
    assert np.all(np.abs(1 / p[signed] - 1) < 0.05)
    g = col(mini, "contacts", "factor_g").astype(float)
    assert np.all(g[pe == 1.0] > 1.3) and np.all(np.abs(g[pe == 0.01] - 1) < 0.01)


def test_rubber_table_orders_the_conductances(mini):
    rows = mini["tables"]["rubber"]["rows"]
    cols = mini["tables"]["rubber"]["columns"]
    for r in rows:
        f = {k: r[cols.index(f"flash_{k}_K")] for k in ("winkler_series", "winkler_parallel", "peclet_series",
                                                         "peclet_parallel")}
        # more conductance, less heating: parallel (λ_e + λ_r) below series (harmonic mean), Péclet below Winkler
        assert f["winkler_parallel"] < f["winkler_series"] and f["peclet_parallel"] < f["peclet_series"]
        assert f["peclet_series"] <= f["winkler_series"] and f["peclet_parallel"] <= f["winkler_parallel"]
        assert r[cols.index("not_usable")] == 0
    # the flash temperature rises with the velocity
    assert rows[-1][cols.index("flash_winkler_series_K")] > 100 * rows[0][cols.index("flash_winkler_series_K")]


def test_the_peak_follows_the_fem_maximum_where_one_mean_factor_cannot(mini):
    f = {x["name"]: x for x in mini["findings"]}
    checks = {c["name"]: c for c in mini["checks"]}
    # one mean factor per contact cannot follow the 3D maximum (at Pe = 1 it is >10 % low) ...
    assert f["peclet_max_mean_factor"]["value"] > 0.1
    # ... the peak of the chain's own heat does, against the FEM on a mesh graded towards it
    assert checks["peclet_max"]["value"] < 0.1 and checks["peclet_max"]["passed"]
    pe = col(mini, "contacts", "peclet_own").astype(float)
    gp = col(mini, "contacts", "peak_factor_g").astype(float)
    g = col(mini, "contacts", "factor_g").astype(float)
    at1 = np.abs(pe - 1.0) < 0.1
    assert np.all((gp[at1] > 1.0) & (gp[at1] < g[at1]))  # the peak falls with Pe, less than the mean
    assert 0.0 < f["heat_outside_contacts"]["value"] < 1.0


@pytest.mark.slow
def test_quick_run_headline_numbers():
    r = V.run(quick=True)
    checks = {c["name"]: c for c in r["checks"]}
    assert all(c["passed"] for c in r["checks"])
    assert checks["pe0_mean"]["value"] < 5e-3
    assert checks["peclet_mean"]["value"] < 0.05
    finding = {f["name"]: f for f in r["findings"]}
    assert checks["peclet_max"]["value"] < 0.1
    assert finding["peclet_max_mean_factor"]["value"] > 0.1
    assert finding["winkler_mean_at_pe10"]["value"] < 0.5
