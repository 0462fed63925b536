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


# --------------------------------------------------------------------------- fem-reference state

STATE_DX = 2e-6


@pytest.fixture(scope="module")
def saved_states(tmp_path_factory):
    """Thermal states of the paper's set-up (n = 512) saved with ``SlideResult.save``, both schemes, and a
    diffusivity at which each one's hottest contact streams at Pe = 1."""
    import mdrflash as m
    from mdrflash import conduction

    d = tmp_path_factory.mktemp("states")
    z = m.self_affine_profile(512, STATE_DX, 1e-6, 0.7, seed=3)
    mat = m.Material(1e6, 1e4, lambda_star=1e-6)
    out = {}
    for scheme in ("paper", "continuum"):
        st = m.slide(z, STATE_DX, mat, vbar=1.0, Fbar=5.0, isothermal=False, scheme=scheme)
        heat = conduction.chain_contacts(st)
        hot = heat.hottest(1)[0]
        out[scheme] = {"path": st.save(d / f"{scheme}.npz"), "kappa": st.velocity * hot.half_width / 2.0,
                       "n_contacts": len(heat.contacts)}
    return out


def _state_argv(s, *tail):
    return ["state", str(s["path"]), "--diffusivity", repr(s["kappa"]), *tail]


def _check_state_contacts(d, kappa, contacts, refine, base_cells):
    from fem_reference import chain

    assert PROVENANCE <= set(d) and d["diffusivity"] == kappa
    assert d["parameters"]["contacts"] == contacts
    assert d["parameters"]["fem_options"] == {"refine": refine, **({"base_cells": base_cells} if base_cells else {})}
    assert d["chains"]["peclet_aware"]["converged"] and d["chains"]["winkler"]["source"] == "state"
    hot = [c["chain_max_dT"] for c in d["contacts"]]
    assert hot == sorted(hot, reverse=True)  # hottest first
    assert d["contacts"][0]["peclet"] == pytest.approx(1.0, rel=1e-12)
    for c in d["contacts"]:
        assert c["fem"]["method"] == "3d" and c["fem"]["heat_flow"] == pytest.approx(c["heat_flow"], rel=1e-10)
        fc, pa = c["fem_corrected"], c["peclet_aware"]
        # the maximum's own 3D mesh: graded towards the peak circle, or finer and ungraded at the rim
        rim = fc["peak_radius"] >= chain.RIM_PEAK_RADIUS
        assert fc["max_mesh"] == ("finer, ungraded (peak at the rim)" if rim else "graded towards the moving peak")
        # the Péclet-aware chain against the FEM of its own heat: the mean to the 5 % even on these
        # coarse meshes (measured <= 2.5 %), the peak from above (a nodal maximum) and within 15 % (<= 11 %)
        assert pa["fem_over_chain"]["mean"] == pytest.approx(1.0, abs=0.05)
        assert 0.85 < pa["fem_over_chain"]["max"] <= 1.01
        assert pa["max_dT"] > pa["max_dT_mean_factor"]


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_state_every_option_on_saved_states_of_both_schemes(saved_states, scheme, capsys, tmp_path):
    s = saved_states[scheme]
    runs = {}
    for refine in (0, 1):
        d = run_json(capsys, _state_argv(s, "--contacts", "hottest:2", "--base-cells", "6", "--refine", str(refine),
                                         "--json"))
        _check_state_contacts(d, s["kappa"], "hottest:2", refine, 6)
        assert len(d["contacts"]) == 2 and d["files"] == []
        runs[refine] = d
    for c0, c1 in zip(runs[0]["contacts"], runs[1]["contacts"]):
        assert c0["index"] == c1["index"] and c1["fem"]["dofs"] > 2 * c0["fem"]["dofs"]  # --refine refines
        assert c1["fem_corrected"]["peak_mesh_dofs"] > c0["fem_corrected"]["peak_mesh_dofs"]
    # every contact, the human table and one field file per contact
    vtu = tmp_path / "fields"
    assert main(_state_argv(s, "--contacts", "all", "--base-cells", "6", "--vtu", str(vtu))) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    lines = cap.out.strip().splitlines()
    assert lines[0].startswith("heat outside contacts") and "Pe" in lines[3]
    rows = lines[4:]
    assert len(rows) == s["n_contacts"] >= 2
    assert sorted(p.name for p in vtu.glob("*.vtu")) == sorted(f"contact_{k}.vtu" for k in range(s["n_contacts"]))
    assert "temperature" in meshio.read(vtu / "contact_0.vtu").point_data
    pe = sorted(float(r.split()[2]) for r in rows)
    assert pe[-1] == pytest.approx(1.0, rel=1e-3)  # the hottest is also the widest here: Pe = 1


@pytest.mark.parametrize("scheme", [pytest.param("paper", marks=pytest.mark.slow), "continuum"])
def test_state_on_the_default_meshes_the_readme_command(saved_states, scheme, capsys):
    # the README's command without --base-cells (it crashed in the peak mesh's options: base_cells=None)
    s = saved_states[scheme]
    d = run_json(capsys, _state_argv(s, "--contacts", "hottest:1", "--json"))
    _check_state_contacts(d, s["kappa"], "hottest:1", 0, None)
    c = d["contacts"][0]
    assert c["fem"]["dofs"] > 30000  # the default 3D mesh (24 cells per quarter turn)
    # on the default meshes the chain meets its FEM closely: mean measured 0.13 %, peak 3.5-3.8 % low
    assert c["peclet_aware"]["fem_over_chain"]["mean"] == pytest.approx(1.0, abs=0.01)
    assert c["peclet_aware"]["fem_over_chain"]["max"] == pytest.approx(1.0, abs=0.06)


def _one_line_error(capsys, code, expected_code, needle):
    assert code == expected_code
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fem-reference: error: ") and needle in err[0], cap.err
    assert "Traceback" not in cap.err and cap.out == ""


@pytest.mark.parametrize("exc, code, needle", [
    (TypeError("unsupported operand type(s) for *: 'float' and 'NoneType'"), 2,
     "internal error (TypeError): unsupported operand"),
    (RuntimeError("boom\nsecond line"), 2, "internal error (RuntimeError): boom second line"),
    (KeyError("base_cells"), 2, "internal error (KeyError): 'base_cells'"),
    (KeyboardInterrupt(), 130, "interrupted"),
])
def test_state_cli_unexpected_errors_are_one_line(saved_states, capsys, monkeypatch, exc, code, needle):
    from fem_reference import chain

    def broken(*args, **kwargs):
        raise exc

    monkeypatch.setattr(chain, "state_crosscheck", broken)
    _one_line_error(capsys, main(_state_argv(saved_states["paper"])), code, needle)


def test_state_cli_solver_failure_and_unwritable_output_are_one_line(saved_states, capsys, monkeypatch, tmp_path):
    from fem_reference import chain, solve

    not_a_dir = tmp_path / "file"
    not_a_dir.write_text("x")
    _one_line_error(capsys, main(_state_argv(saved_states["paper"], "--contacts", "hottest:1", "--base-cells", "6",
                                             "--vtu", str(not_a_dir))), 2, str(not_a_dir))

    def failing(*args, **kwargs):
        raise solve.SolverError("GMRES did not converge")

    monkeypatch.setattr(chain, "state_crosscheck", failing)
    _one_line_error(capsys, main(_state_argv(saved_states["paper"])), 1, "GMRES did not converge")
    # a bad --base-cells is bad input (the mesh's own check)
    monkeypatch.undo()
    _one_line_error(capsys, main(_state_argv(saved_states["paper"], "--contacts", "hottest:1", "--base-cells", "2")),
                    2, "base_cells")


def test_state_cli_error_as_a_process(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a state")
    proc = subprocess.run([sys.executable, "-m", "fem_reference.cli", "state", str(bad), "--diffusivity", "1e-7"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2 and proc.stdout == ""
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "bad.npz" in err[0] and "Traceback" not in proc.stderr
