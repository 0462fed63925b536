"""The ``fem-reference`` command-line contract (keys, provenance, exit codes)."""

import json
import shutil
import subprocess
import sys

import meshio
import numpy as np
import pytest

from fem_reference import analytic as A
from fem_reference.cli import main

PROVENANCE = {"version", "git_commit", "parameters", "timings", "seconds"}


def run_json(capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out
    assert code == 0
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert len(lines) == 1  # one JSON object
    return json.loads(lines[0])


def test_disk_isothermal_json(capsys):
    d = run_json(capsys, ["disk", "--bc", "isothermal", "--peclet", "0", "--json"])
    assert {"peclet", "conductance_ratio", "dofs", "seconds"} <= set(d)
    assert PROVENANCE <= set(d)
    assert d["peclet"] == pytest.approx(0.0, abs=0)
    assert d["conductance_ratio"] == pytest.approx(1.0, rel=5e-3)
    assert d["parameters"]["bc"] == "isothermal"


def test_disk_flux_json_in_units_of_qa_over_lambda(capsys):
    d = run_json(capsys, ["disk", "--bc", "flux", "--peclet", "0", "--json"])
    assert {"mean_temperature", "max_temperature", "dofs", "seconds"} <= set(d)
    assert d["mean_temperature"] == pytest.approx(8 / (3 * np.pi), rel=5e-3)
    assert d["max_temperature"] == pytest.approx(1.0, rel=5e-3)


def test_two_body_json(capsys):
    d = run_json(capsys, ["two-body", "--lambda1", "1", "--lambda2", "3", "--json"])
    assert d["conductance_ratio"] == pytest.approx(1.0, rel=5e-3)
    assert d["lambda_star"] == pytest.approx(A.series_conductivity(1, 3), rel=1e-14)
    assert PROVENANCE <= set(d)


def test_refine_changes_resolution(capsys):
    d0 = run_json(capsys, ["disk", "--bc", "isothermal", "--json"])
    d2 = run_json(capsys, ["disk", "--bc", "isothermal", "--refine", "2", "--json"])
    assert d2["dofs"] > 3 * d0["dofs"]
    assert abs(d2["conductance_ratio"] - 1) < 0.6 * abs(d0["conductance_ratio"] - 1)


def test_vtu_and_png_options(capsys, tmp_path):
    vtu, png = tmp_path / "t.vtu", tmp_path / "t.png"
    d = run_json(capsys, ["two-body", "--lambda1", "2", "--lambda2", "2", "--json", "--vtu", str(vtu), "--png", str(png)])
    m = meshio.read(vtu)
    assert {"temperature", "heat_flux"} <= set(m.point_data)
    assert m.points.shape[0] == d["dofs"]
    assert png.stat().st_size > 1000


@pytest.mark.parametrize(
    "argv",
    [
        ["disk", "--bc", "isothermal", "--peclet", "-1"],
        ["disk", "--bc", "flux", "--peclet", "nan", "--json"],
        ["disk", "--peclet", "abc"],
        ["disk", "--refine", "-1"],
        ["disk", "--refine", "99"],
        ["disk", "--bc", "robin"],
        ["two-body", "--lambda1", "0", "--lambda2", "1"],
        ["two-body", "--lambda1", "1"],
        ["disk", "--outer-radius", "1"],
        ["nonsense"],
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_subprocess_exit_code_and_stderr():
    proc = subprocess.run(
        [sys.executable, "-m", "fem_reference.cli", "disk", "--peclet", "-3", "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.strip().splitlines() == ["fem-reference: error: peclet must be in [0, 100], got -3.0"]


@pytest.mark.skipif(shutil.which("fem-reference") is None, reason="console script not installed (pip install -e .)")
def test_console_script():
    proc = subprocess.run(["fem-reference", "two-body", "--lambda1", "1", "--lambda2", "1", "--json"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0
    assert json.loads(proc.stdout)["conductance_ratio"] == pytest.approx(1.0, rel=5e-3)
