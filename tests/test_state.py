"""Saved states (``mdrflash slide --save``, :func:`mdrflash.save_state`/:func:`load_state`)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import mdrflash as m
from conftest import DX, profile


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_round_trip_and_re_solve(tmp_path, scheme):
    """A saved state reads back field by field, and its inputs re-create the same solve."""
    z = profile(512, 0.7)
    mt = m.Material(1e6, 1e4, lambda_star=1e-6)
    r = m.slide(z, DX, mt, vbar=1.0, Fbar=5.0, isothermal=False, scheme=scheme)
    path = m.save_state(r, tmp_path / "s")
    assert path.endswith(".npz")
    q = m.load_state(path)
    for name in ("mu", "normal_force", "indentation", "n_contact", "contact_length", "dT_flash",
                 "residual", "iterations", "scheme", "power", "isothermal", "status"):
        assert getattr(q, name) == getattr(r, name), name
    for name in ("w", "f", "contact", "p", "T", "tau", "profile"):
        assert np.array_equal(getattr(q, name), getattr(r, name)), name
    if scheme == "continuum":
        assert np.array_equal(q.contact_part, r.contact_part, equal_nan=True)
    else:
        assert q.contact_part is None
    assert q.material == mt and q.provenance["version"] == m.__version__
    again = m.slide(q.profile, q.dx, q.material, **q.inputs)
    assert again.mu == r.mu and np.array_equal(again.T, r.T)


def test_bad_state_files(tmp_path):
    with pytest.raises(m.ParameterError, match="not found"):
        m.load_state(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", a=np.arange(3))
    with pytest.raises(m.ParameterError, match="not an mdrflash state"):
        m.load_state(tmp_path / "other.npz")
    z = profile(128, 0.7)
    r = m.slide(z, DX, m.Material(1e6, 1e4), vbar=1.0, Fbar=5.0)
    path = m.save_state(r, tmp_path / "s.npz")
    with np.load(path) as d:
        arrays = {k: d[k] for k in d.files}
    meta = json.loads(str(arrays["meta"]))
    meta["mdrflash_version"] = "0.0.1"
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "old.npz", **arrays)
    with pytest.raises(m.ParameterError, match="written by mdrflash 0.0.1"):
        m.load_state(tmp_path / "old.npz")
    with pytest.raises(m.ParameterError, match="one mdrflash.SlideResult"):
        m.save_state([r, r], tmp_path / "two.npz")


def test_cli_save(tmp_path):
    zf = tmp_path / "z.npy"
    np.save(zf, profile(256, 0.7))
    out = tmp_path / "state.npz"
    cmd = [sys.executable, "-m", "mdrflash.cli", "slide", "--profile", str(zf), "--dx", str(DX),
           "--shear-modulus", "1e6", "--viscosity", "1e4", "--vbar", "1", "--Fbar", "5",
           "--lambda-star", "1e-6", "--scheme", "continuum", "--save", str(out), "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    q = m.load_state(out)
    assert q.mu == pytest.approx(d["mu"], rel=1e-15) and q.scheme == "continuum"
    assert q.provenance["parameters"]["scheme"] == "continuum"
