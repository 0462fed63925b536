"""validation/check_fem_state.py (quick): the contract of a validation script and its numbers."""

import numpy as np
import pytest


@pytest.mark.slow
def test_check_fem_state_quick(tmp_path):
    from validation import check_fem_state as V

    r = V.run(quick=True)
    assert {"name", "title", "summary", "parameters", "checks", "findings", "tables", "data", "states", "fields",
            "timings"} <= set(r)
    checks = {c["name"]: c for c in r["checks"]}
    assert all(c["passed"] for c in r["checks"]), [c for c in r["checks"] if not c["passed"]]
    assert checks["pe0_mean"]["value"] < 5e-3
    # the maximum: one factor per contact cannot follow it (a finding, reported, not hidden)
    finding = {f["name"]: f for f in r["findings"]}
    assert finding["peclet_max_target"]["value"] > 0.1
    rows = r["tables"]["contacts"]["rows"]
    cols = r["tables"]["contacts"]["columns"]
    pe = np.array([row[cols.index("peclet")] for row in rows])
    ratio = np.array([row[cols.index("fem_over_winkler_mean")] for row in rows])
    assert np.all(ratio[pe == pe.max()] < ratio[pe == pe.min()])  # the moving body removes more heat
    assert "hottest_contact_pe1_3d" in r["fields"]
    figs = V.plot(r, tmp_path)
    assert (tmp_path / "check_fem_state.png").stat().st_size > 10000 and len(figs) == 1
