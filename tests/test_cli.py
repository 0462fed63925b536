"""The `mdrflash` command line: surface, slide (JSON contract), demo, bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

import mdrflash as m
from mdrflash.cli import main

KEYS = {"mu", "normal_force", "tangential_force", "indentation", "n_contact",
        "contact_fraction", "contact_slope", "rms_slope", "vbar", "Fbar", "force_residual"}
THERMAL = {"dT_mean", "dT_flash", "iterations", "residual", "energy_residual"}


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def zfile(tmp_path, capsys):
    path = tmp_path / "z.npy"
    code, _, _ = run(["surface", "--n", "1000", "--dx", "2e-6", "--rms-height", "1e-6",
                      "--hurst", "0.7", "--seed", "1", "--out", str(path)], capsys)
    assert code == 0
    return path


SLIDE = ["--dx", "2e-6", "--shear-modulus", "1e6", "--viscosity", "1e4"]


def test_surface_matches_api(zfile):
    z = np.load(zfile)
    assert np.array_equal(z, m.self_affine_profile(1000, 2e-6, 1e-6, 0.7, seed=1))
    prov = json.loads(open(str(zfile) + ".json").read())
    assert prov["parameters"]["hurst"] == 0.7 and prov["version"] == m.__version__
    assert "git_commit" in prov and "seconds" in prov["timings"]


def test_slide_json_isothermal(zfile, capsys):
    code, out, _ = run(["slide", "--profile", str(zfile), *SLIDE, "--vbar", "0.3", "--Fbar",
                        "2", "--isothermal", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert KEYS <= set(d)
    assert d["provenance"]["parameters"]["vbar"] == 0.3 and d["provenance"]["version"]
    r = m.slide(np.load(zfile), 2e-6, m.Material(1e6, 1e4), vbar=0.3, Fbar=2.0)
    assert d["mu"] == r.mu and d["n_contact"] == r.n_contact
    assert abs(d["normal_force"] - 2.0 * 8.0 * np.std(np.load(zfile))) <= 1e-10 * d["normal_force"]


def test_slide_json_thermal_and_text_profile(zfile, tmp_path, capsys):
    txt = tmp_path / "z.txt"
    np.savetxt(txt, np.load(zfile))
    code, out, _ = run(["slide", "--profile", str(txt), *SLIDE, "--velocity", "1e-3",
                        "--normal-force", "1e-5", "--lambda-star", "1e-6", "--power",
                        "dissipated", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert (KEYS | THERMAL) <= set(d)
    mat = m.Material(1e6, 1e4, lambda_star=1e-6)
    r = m.slide(np.loadtxt(txt), 2e-6, mat, velocity=1e-3, normal_force=1e-5,
                isothermal=False, power="dissipated")
    assert abs(d["dT_flash"] - r.dT_flash) <= 1e-12 * r.dT_flash
    assert d["iterations"] == r.iterations
    assert d["status"] == r.status.label and d["status_message"] == r.status_message


def test_slide_isothermal_viscosity_with_temperatures(zfile, capsys):
    code, out, _ = run(["slide", "--profile", str(zfile), *SLIDE, "--vbar", "0.3", "--Fbar",
                        "2", "--isothermal", "--lambda-star", "1e-6", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert (KEYS | THERMAL) <= set(d) and d["residual"] is None
    r = m.slide(np.load(zfile), 2e-6, m.Material(1e6, 1e4, lambda_star=1e-6), vbar=0.3, Fbar=2.0)
    assert abs(d["dT_mean"] - r.dT_mean) <= 1e-12 * abs(r.dT_mean)


def test_slide_2d_prints_list(tmp_path, capsys):
    Z = m.self_affine_profiles(500, 2e-6, 1e-6, 0.7, 3, seed=2)
    path = tmp_path / "Z.npy"
    np.save(path, Z)
    code, out, _ = run(["slide", "--profile", str(path), *SLIDE, "--vbar", "1", "--Fbar", "1",
                        "--isothermal", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert isinstance(d, list) and len(d) == 3
    assert len({row["mu"] for row in d}) == 3


@pytest.mark.parametrize("extra,word", [
    (["--vbar", "-1", "--Fbar", "1", "--isothermal"], "vbar"),
    (["--vbar", "1", "--Fbar", "1"], "isothermal"),
    (["--vbar", "1", "--velocity", "1", "--Fbar", "1", "--isothermal"], "velocity"),
    (["--vbar", "1", "--isothermal"], "normal-force"),
    (["--vbar", "1", "--Fbar", "1", "--isothermal", "--shear-modulus", "-5"], "shear_modulus"),
])
def test_slide_bad_input_exit2_one_line(zfile, capsys, extra, word):
    code, out, err = run(["slide", "--profile", str(zfile), *SLIDE, *extra], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and "Traceback" not in err


def test_bad_profile_file(tmp_path, capsys):
    bad = tmp_path / "bad.npy"
    np.save(bad, np.array([0.0, np.nan, 1.0]))
    code, _, err = run(["slide", "--profile", str(bad), *SLIDE, "--vbar", "1", "--Fbar", "1",
                        "--isothermal"], capsys)
    assert code == 2 and "profile" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(["slide", "--profile", str(tmp_path / "missing.npy"), *SLIDE, "--vbar",
                        "1", "--Fbar", "1", "--isothermal"], capsys)
    assert code == 2 and "not found" in err


def test_surface_bad_hurst(tmp_path, capsys):
    code, _, err = run(["surface", "--n", "100", "--dx", "1e-6", "--rms-height", "1e-6",
                        "--hurst", "4", "--out", str(tmp_path / "z.npy")], capsys)
    assert code == 2 and "hurst" in err and "[-1, 3]" in err


def test_console_script_subprocess(zfile):
    """The installed entry point behaves as main() (exit code, JSON on stdout)."""
    p = subprocess.run([sys.executable, "-m", "mdrflash.cli", "slide", "--profile", str(zfile),
                        *SLIDE, "--vbar", "1", "--Fbar", "1", "--isothermal", "--json"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert KEYS <= set(json.loads(p.stdout))
    p = subprocess.run([sys.executable, "-m", "mdrflash.cli", "slide", "--profile", str(zfile),
                        *SLIDE, "--vbar", "0", "--Fbar", "1", "--isothermal"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 2 and p.stderr.count("\n") == 1


# --------------------------------------------------------------------------- measured surfaces

MATERIAL = ["--shear-modulus", "1e6", "--viscosity", "1e4"]


@pytest.fixture
def xy_scan(tmp_path):
    """A profilometer-style x-y text scan in µm (non-periodic piece of a long profile)."""
    z = m.self_affine_profile(4096, 1e-6, 1e-6, 0.7, seed=5)[100:700] * 1e6
    path = tmp_path / "scan.txt"
    np.savetxt(path, np.c_[np.arange(600) * 1.0, z], header="x [um]  height [um]")
    return path


def test_slide_topography_equals_api(xy_scan, capsys):
    code, out, err = run(["slide", "--topography", str(xy_scan), "--unit", "um", *MATERIAL,
                          "--vbar", "0.3", "--Fbar", "2", "--isothermal", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    p = m.read_profile(str(xy_scan), unit="um")
    r = m.slide(p.heights, p.dx, m.Material(1e6, 1e4), vbar=0.3, Fbar=2.0)
    assert d["mu"] == r.mu and d["n_contact"] == r.n_contact
    par = d["provenance"]["parameters"]
    assert par["dx"] == p.dx == 1e-6 and len(par["source_sha256"]) == 64
    assert par["surface"]["periodisation"] == "closing tilt" and par["surface"]["n_measured"] == 600
    code, out, _ = run(["slide", "--topography", str(xy_scan), "--unit", "um", "--dx", "2e-6",
                        *MATERIAL, "--vbar", "0.3", "--Fbar", "2", "--isothermal", "--json"],
                       capsys)
    assert code == 0 and json.loads(out)["provenance"]["parameters"]["surface"]["resampled"]


def test_surface_from_topography_map_and_line(tmp_path, xy_scan, capsys):
    h = m.self_affine_profiles(64, 1e-6, 1e-6, 0.7, 64, seed=3) * 1e9   # any 64x64 map, nm
    mp = tmp_path / "map.npy"
    np.save(mp, h)
    out = tmp_path / "sub.npy"
    code, _, err = run(["surface", "--from-topography", str(mp), "--unit", "nm", "--pixel-size",
                        "1000", "--n", "200", "--dx", "1e-6", "--seed", "4", "--realisation",
                        "2", "--out", str(out)], capsys)
    assert code == 0, err
    ref = m.mdr_substitute_profile(h * 1e-9, n=200, dx=1e-6, seed=4, realisation=2, unit="m",
                                   pixel_size=1e-6)
    z = np.load(out)
    assert np.max(np.abs(z - ref.heights)) < 1e-12 * np.abs(ref.heights).max()
    prov = json.loads(open(str(out) + ".json").read())
    par = prov["parameters"]
    assert par["kind"] == "map" and par["seed"] == 4 and par["realisation"] == 2
    assert len(par["source_sha256"]) == 64 and par["surface"]["window"] == "hann"
    back = m.read_profile(str(out))                     # mdrflash's own file: metres, periodic
    assert back.dx == 1e-6 and np.max(np.abs(back.heights - (z - z.mean()))) < 1e-20
    txt = tmp_path / "line.txt"
    code, _, err = run(["surface", "--from-topography", str(xy_scan), "--unit", "um", "--dx",
                        "2e-6", "--out", str(txt)], capsys)
    assert code == 0, err
    line = m.read_profile(str(xy_scan), unit="um", dx=2e-6)
    assert np.max(np.abs(np.loadtxt(txt) - line.heights)) < 1e-15


@pytest.mark.parametrize("args, word", [
    (["slide", "--topography", "{scan}", *MATERIAL, "--vbar", "1", "--Fbar", "1",
      "--isothermal"], "unit"),
    (["slide", "--topography", "{map}", "--unit", "m", "--pixel-size", "1e-6", *MATERIAL,
      "--vbar", "1", "--Fbar", "1", "--isothermal"], "--line"),
    (["slide", "--topography", "{nan}", "--unit", "m", "--pixel-size", "1e-6", *MATERIAL,
      "--vbar", "1", "--Fbar", "1", "--isothermal"], "NaN"),
    (["slide", "--topography", "{scan}", "--unit", "parsec", *MATERIAL, "--vbar", "1",
      "--Fbar", "1", "--isothermal"], "unknown length unit"),
    (["slide", "--profile", "{nan}", "--line", "2", *SLIDE, "--vbar", "1", "--Fbar", "1",
      "--isothermal"], "--topography"),
    (["slide", "--profile", "{nan}", *MATERIAL, "--vbar", "1", "--Fbar", "1",
      "--isothermal"], "--dx"),
    (["surface", "--from-topography", "{map}", "--unit", "m", "--pixel-size", "1e-6", "--n",
      "64", "--dx", "1e-6", "--out", "{out}"], "--seed"),
    (["surface", "--from-topography", "{map}", "--unit", "m", "--pixel-size", "1e-6", "--n",
      "64", "--dx", "1e-6", "--seed", "1", "--hurst", "0.7", "--out", "{out}"], "--hurst"),
    (["surface", "--n", "64", "--dx", "1e-6", "--out", "{out}"], "--rms-height"),
    (["surface", "--from-topography", "{scan}", "--unit", "um", "--n", "7", "--out", "{out}"],
     "--n"),
])
def test_measured_bad_input_exit2_one_line(tmp_path, xy_scan, capsys, args, word):
    np.save(tmp_path / "map.npy", np.ones((16, 16)))
    np.save(tmp_path / "nan.npy", np.r_[np.ones(30), np.nan])
    paths = dict(scan=str(xy_scan), map=str(tmp_path / "map.npy"),
                 nan=str(tmp_path / "nan.npy"), out=str(tmp_path / "o.npy"))
    code, _, err = run([a.format(**paths) for a in args], capsys)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and word in lines[0] and "Traceback" not in err, err


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_slide_json_always_has_contact_length_and_energy_residual(zfile, capsys, scheme):
    """Every --json carries the contact measure and the energy residual, isothermal too, and
    says which scheme produced the numbers (equal to the API's)."""
    code, out, _ = run(["slide", "--profile", str(zfile)] + SLIDE +
                       ["--vbar", "0.1", "--Fbar", "0.5", "--isothermal", "--scheme", scheme,
                        "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    assert {"contact_length", "energy_residual", "released_power", "scheme"} <= set(d)
    r = m.slide(np.load(zfile), 2e-6, m.Material(1e6, 1e4), vbar=0.1, Fbar=0.5, scheme=scheme)
    assert d["scheme"] == scheme
    assert d["contact_length"] == pytest.approx(r.contact_length, rel=1e-15)
    assert d["energy_residual"] == pytest.approx(r.energy_residual, rel=1e-12)


@pytest.mark.parametrize("extra,word", [(["--scheme", "foo"], "scheme"),
                                         (["--scheme", "continuum", "--elastic-term", "paper"],
                                          "elastic_term")])
def test_slide_bad_scheme_exit2_one_line(zfile, capsys, extra, word):
    code, _, err = run(["slide", "--profile", str(zfile)] + SLIDE +
                       ["--vbar", "1", "--Fbar", "1", "--isothermal"] + extra, capsys)
    assert code == 2 and word in err and len(err.strip().splitlines()) == 1
