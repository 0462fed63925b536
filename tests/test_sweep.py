"""Sweeps (issue 5): configuration, identical results on every executor, checkpoint/resume
(also after SIGKILL and SIGINT of a real process), single-point re-runs, NetCDF output, CLI."""

import concurrent.futures as cf
import copy
import dataclasses
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import mdrflash.solver
import mdrflash.sweep as sw
from mdrflash import paper
from mdrflash.cli import main
from mdrflash.errors import ParameterError
from mdrflash.fit import fit_dataset
from mdrflash.status import FORCE_JUMPS, Status

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLES = os.path.join(ROOT, "examples")
HELPER = os.path.join(ROOT, "tests", "_sweep_helpers", "blocking_sweep.py")

# a small thermal sweep: 2 H x 3 vbar x 2 Fbar x 6 realisations of n = 256 sites
SMALL = {
    "surface": {"n": 256, "dx": 2e-6, "rms_height": 1e-6, "hurst": [0.3, 1.5],
                "realisations": 6, "seed": 7},
    "material": {"shear_modulus": 1e6, "viscosity": 1e4, "lambda_star": 1e-6, "T0": 300.0,
                 "activation": 8.67, "power": "paper"},
    "axes": {"vbar": {"logspace": [0.03, 3.0, 3]}, "Fbar": [0.5, 5.0]},
}


def small(**changes):
    d = copy.deepcopy(SMALL)
    for key, value in changes.items():
        table, name = key.split("__")
        d.setdefault(table, {})[name] = value
    return sw.SweepConfig.from_dict(d)


def write_toml(path, d):
    """Minimal TOML writer for the flat tables used here."""
    def val(v):
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        return repr(v)
    with open(path, "w") as fh:
        for table, body in d.items():
            fh.write(f"[{table}]\n")
            for k, v in body.items():
                fh.write(f"{k} = {val(v)}\n")
    return str(path)


@pytest.fixture(scope="module")
def small_serial():
    return sw.run_sweep(small(), progress=False)


def assert_same_results(a, b):
    xr.testing.assert_identical(sw.strip_run_attrs(a), sw.strip_run_attrs(b))


# ------------------------------------------------------------------------------ configuration

def test_issue_toml_parses_to_the_stated_grid():
    c = sw.SweepConfig.from_toml(os.path.join(EXAMPLES, "issue5_sweep.toml"))
    assert c.dims == ("hurst", "vbar", "Fbar", "realisation")
    assert c.shape == (3, 16, 3, 200)
    assert c.hurst == (-0.5, 0.7, 2.0)
    assert c.Fbar == (0.5, 5.0, 50.0)
    # logspace endpoints exact, decades exact, log-uniform spacing
    assert c.vbar[0] == pytest.approx(0.01, rel=0, abs=0)
    assert c.vbar[-1] == pytest.approx(10.0, rel=0, abs=0)
    assert 0.1 in c.vbar and 1.0 in c.vbar
    np.testing.assert_allclose(np.diff(np.log10(c.vbar)), 0.2, rtol=1e-10)
    assert c.thermal and not c.isothermal
    assert c.lambda_star == pytest.approx(1e-6, rel=1e-15)


@pytest.mark.parametrize("path", ["issue5_sweep.toml", "quick_sweep.toml", "paper_full.toml"])
def test_to_dict_round_trip(path):
    for c in sw.load_sweeps(os.path.join(EXAMPLES, path)):
        d = c.to_dict()
        assert sw.SweepConfig.from_dict(json.loads(json.dumps(d))) == c
        assert c.config_hash() == sw.SweepConfig.from_dict(d).config_hash()


def test_paper_full_toml_is_the_paper_set():
    from_file = sw.load_sweeps(os.path.join(EXAMPLES, "paper_full.toml"))
    assert from_file == paper.paper_sweeps()
    assert [c.name for c in from_file] == ["map", "vbar_cut", "Fbar_cut"]
    assert sum(c.n_points for c in from_file) == 16 * 16 + 2 * 9 * 16
    assert {c.realisations for c in from_file} == {200}
    cut_v, cut_f = from_file[1], from_file[2]
    assert cut_v.Fbar == (0.5,) and cut_f.vbar == (0.1,)
    np.testing.assert_allclose(cut_v.hurst, np.linspace(-1, 3, 9), rtol=0, atol=1e-15)
    with pytest.raises(ParameterError, match="3 sweeps"):
        sw.SweepConfig.from_toml(os.path.join(EXAMPLES, "paper_full.toml"))


@pytest.mark.parametrize("where", ["surface", "axes"])
def test_axes_may_be_given_in_surface_or_axes(where):
    d = copy.deepcopy(SMALL)
    hurst = d["surface"].pop("hurst")
    vbar = d["axes"].pop("vbar")
    d[where]["hurst"] = hurst
    d[where]["vbar"] = vbar
    assert sw.SweepConfig.from_dict(d) == small()


@pytest.mark.parametrize("change, message", [
    ({"surface": {"hurst": [3.5]}}, "hurst must be in"),
    ({"axes": {"hurst": [0.5]}}, "given twice"),
    ({"surface": {"colour": 1}}, "unknown key surface.colour"),
    ({"tables": {"x": 1}}, "unknown top-level key"),
    ({"axes": {"Fbar": [0.5, 0.5]}}, "distinct"),
    ({"axes": {"Fbar": [0.5, -1.0]}}, "Fbar must be in"),
    ({"axes": {"vbar": {"logspace": [0.0, 1.0, 3]}}}, "logspace bounds"),
    ({"axes": {"vbar": {"geomspace": [0.1, 1.0, 3]}}}, "a table value must be"),
    ({"surface": {"n": 1000.5}}, "n must be an integer"),
    ({"surface": {"realisations": 0}}, "realisations must be an integer >= 1"),
    ({"material": {"Lambda": 0.3}}, "give Lambda or a conductivity"),
    ({"material": {"power": "heat"}}, "power must be one of"),
    ({"material": {"isothermal": False, "lambda_star": None}}, "needs lambda_star"),
])
def test_bad_configurations_raise_parameter_error(change, message):
    d = copy.deepcopy(SMALL)
    for table, body in change.items():
        for k, v in body.items():
            if v is None:
                d[table].pop(k)
            else:
                d.setdefault(table, {})[k] = v
    with pytest.raises(ParameterError, match=message):
        sw.SweepConfig.from_dict(d)


def test_missing_keys_are_named():
    d = copy.deepcopy(SMALL)
    del d["surface"]["seed"]
    del d["material"]["viscosity"]
    with pytest.raises(ParameterError, match="seed, shear_modulus|seed, viscosity"):
        sw.SweepConfig.from_dict(d)


def test_config_hash_tracks_numbers_not_name():
    base = small()
    assert dataclasses.replace(base, name="other").config_hash() == base.config_hash()
    for change in ({"seed": 8}, {"realisations": 7}, {"activation": 8.0}, {"T0": 301.0},
                   {"vbar": (0.03, 0.3)}, {"power": "dissipated"}):
        assert dataclasses.replace(base, **change).config_hash() != base.config_hash(), change


def test_optional_axes_become_dimensions():
    c = small(material__activation=[8.67, 20.0], material__power=["paper", "dissipated"])
    assert c.dims == ("hurst", "vbar", "Fbar", "activation", "power", "realisation")
    assert c.shape == (2, 3, 2, 2, 2, 6)
    assert small(material__activation=8.0).dims == ("hurst", "vbar", "Fbar", "realisation")


# ------------------------------------------------------------------------------ executors

def test_dataset_layout_units_and_provenance(small_serial):
    ds = small_serial
    assert tuple(ds["mu"].dims) == ("hurst", "vbar", "Fbar", "realisation")
    assert ds["mu"].shape == (2, 3, 2, 6)
    for name, units in [("mu", "1"), ("dT_flash", "K"), ("dT_mean", "K"), ("indentation", "m"),
                        ("contact_fraction", "1"), ("iterations", "1")]:
        assert ds[name].attrs["units"] == units
        assert ds[name].attrs["long_name"]
    assert ds["converged"].dtype == bool
    assert ds.attrs["T0"] == pytest.approx(300.0, rel=1e-15)
    prov = json.loads(ds.attrs["provenance"])
    assert {"version", "git_commit", "command", "host", "created", "parameters",
            "timings"} <= set(prov)
    assert sw.SweepConfig.from_dict(json.loads(ds.attrs["config"])) == small()
    assert ds.attrs["n_nonconverged"] == int((~ds["converged"]).sum())
    # heating is on: flash above mean, both positive where converged
    ok = ds["converged"].values
    assert np.all(ds["dT_flash"].values[ok] > 0)
    assert np.all(ds["dT_flash"].values[ok] >= ds["dT_mean"].values[ok])


def test_status_and_converged_agree(small_serial):
    ds = small_serial
    st, ok = ds["status"].values, ds["converged"].values
    # converged: converged, or a (thermal) jump met within the solver's tolerance
    assert np.all(np.isin(st[ok], (Status.CONVERGED,) + FORCE_JUMPS))
    failed = np.isin(st, [s for s in Status if s.failed])
    assert np.all(~ok[failed])
    assert np.all(np.isnan(ds["dT_flash"].values[failed]))
    assert np.all(np.isnan(ds["mu"].values[failed]))


def test_process_pool_equals_serial(small_serial, tmp_path):
    out = tmp_path / "pool.nc"
    pooled = sw.run_sweep(small(), out, workers=2, progress=False)
    assert_same_results(small_serial, pooled)
    assert_same_results(small_serial, sw.open_results(out))
    assert sorted(os.listdir(tmp_path)) == ["pool.nc"]   # no temporary files, chunks removed
    assert "process pool (2 workers" in json.loads(pooled.attrs["provenance"])["parameters"][
        "executor"]


@pytest.mark.parametrize("how", ["local", "address"])
def test_dask_cluster_equals_serial(small_serial, how):
    """A real Dask LocalCluster (2 worker processes): started by run_sweep ("local"), or
    started here and reached through its scheduler address."""
    distributed = pytest.importorskip("distributed")
    if how == "local":
        on_dask = sw.run_sweep(small(), scheduler="local", workers=2, progress=False)
        assert "LocalCluster" in json.loads(on_dask.attrs["provenance"])["parameters"][
            "executor"]
    else:
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster:
            on_dask = sw.run_sweep(small(), scheduler=cluster.scheduler_address,
                                   chunk_realisations=4, progress=False)
            assert on_dask.attrs["chunks_computed"] == 24
    assert_same_results(small_serial, on_dask)


def test_dask_is_imported_only_when_asked_for(monkeypatch):
    code = ("import dataclasses, sys, mdrflash.sweep as sw; "
            "c = sw.SweepConfig.from_toml(sys.argv[1]); "
            "sw.run_sweep(dataclasses.replace(c, realisations=1, hurst=(0.7,)), "
            "progress=False); print('distributed' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code,
                          os.path.join(EXAMPLES, "quick_sweep.toml")], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == "False"     # (xarray itself may import dask; distributed it does not)
    monkeypatch.setitem(sys.modules, "distributed", None)     # as if not installed
    with pytest.raises(ParameterError, match="needs dask.distributed"):
        sw.run_sweep(small(), scheduler="local", progress=False)


def test_any_executor_and_chunking_give_the_same_numbers(small_serial):
    with cf.ThreadPoolExecutor(2) as ex:
        threaded = sw.run_sweep(small(), executor=ex, chunk_realisations=4, progress=False)
    assert threaded.attrs["chunks_computed"] == 12 * 2    # chunks of 4 and 2 realisations
    for name in sw.VARIABLES:
        xr.testing.assert_identical(threaded[name], small_serial[name])


@pytest.mark.parametrize("hurst, vbar, Fbar, r", [(0.3, 0.03, 0.5, 0), (1.5, 3.0, 5.0, 5),
                                                  (0.3, 0.3, 5.0, 3)])
def test_one_point_rerun_alone_equals_the_sweep(small_serial, hurst, vbar, Fbar, r):
    alone = sw.run_point(small(), hurst, vbar, Fbar, r)
    entry = small_serial.sel(hurst=hurst, vbar=vbar, Fbar=Fbar, realisation=r)
    for name in sw.VARIABLES:
        a, b = alone[name], entry[name].item()
        assert (a == b) or (np.isnan(a) and np.isnan(b)), (name, a, b)  # bitwise


def test_run_point_with_extra_axes_and_lambda():
    c = small(material__activation=[8.67, 20.0], material__lambda_star=None,
              material__Lambda=[0.2, 2.0])
    ds = sw.run_sweep(c, progress=False)
    alone = sw.run_point(c, 1.5, 0.3, 5.0, 2, activation=20.0, Lambda=2.0)
    entry = ds.sel(hurst=1.5, vbar=0.3, Fbar=5.0, activation=20.0, Lambda=2.0, realisation=2)
    assert alone["dT_flash"] == entry["dT_flash"].item()
    with pytest.raises(ParameterError, match="Lambda"):
        sw.run_point(c, 1.5, 0.3, 5.0, 2, activation=20.0)
    # more coupling, more heating (Λ = G h^2/(λ* τ0 T0))
    hot = ds["dT_mean"].sel(Lambda=2.0).mean().item()
    cold = ds["dT_mean"].sel(Lambda=0.2).mean().item()
    assert hot > 3 * cold


def test_lambda_axis_equals_the_conductivity_it_stands_for():
    lam = 1e-6
    Lambda = 1e6 * 1e-12 / (lam * 1e-2 * 300.0)    # G h^2 / (λ* τ0 T0)
    by_lambda = sw.run_point(small(material__lambda_star=None, material__Lambda=Lambda),
                             1.5, 0.3, 5.0, 1)
    by_star = sw.run_point(small(), 1.5, 0.3, 5.0, 1)
    for name in ("dT_flash", "dT_mean", "mu"):
        assert by_lambda[name] == pytest.approx(by_star[name], rel=1e-9)


def test_common_random_numbers_across_hurst():
    """Realisation r has the same phases at every H: the profiles differ only in amplitudes."""
    from mdrflash.surface import realisation_rng, self_affine_profile
    a = np.fft.rfft(self_affine_profile(256, 2e-6, 1e-6, 0.3, rng=realisation_rng(7, 4)))
    b = np.fft.rfft(self_affine_profile(256, 2e-6, 1e-6, 1.5, rng=realisation_rng(7, 4)))
    c = np.fft.rfft(self_affine_profile(256, 2e-6, 1e-6, 1.5, rng=realisation_rng(7, 5)))
    k = slice(1, 128)
    np.testing.assert_allclose(np.angle(a[k] / b[k]), 0.0, atol=1e-9)
    assert np.max(np.abs(np.angle(a[k] / c[k]))) > 1.0


def test_nonconverged_solves_are_recorded_not_dropped(monkeypatch):
    """A failed solve (here forced by wrapping the solver) stays in the dataset, flagged."""
    real = mdrflash.solver.slide_observables

    def failing_row1(*args, **kw):
        obs = {k: v.copy() for k, v in real(*args, **kw).items()}
        obs["converged"][1] = False
        obs["status"][1] = Status.INCONSISTENT_CONTACT
        obs["status_site"][1] = 3
        for name in ("mu", "dT_flash", "dT_mean"):
            obs[name][1] = float("nan")
        return obs

    monkeypatch.setattr(mdrflash.solver, "slide_observables", failing_row1)
    c = small(surface__hurst=[1.5], axes__vbar=[0.3], axes__Fbar=[5.0], surface__realisations=3)
    ds = sw.run_sweep(c, progress=False)
    assert ds["mu"].shape == (1, 1, 1, 3)
    row = ds.isel(hurst=0, vbar=0, Fbar=0)
    assert list(row["converged"].values) == [True, False, True]
    assert int(row["status"][1]) == Status.INCONSISTENT_CONTACT == 3
    assert np.isnan(row["dT_flash"][1].item()) and np.isfinite(row["dT_flash"][0].item())
    assert ds.attrs["n_nonconverged"] == 1
    assert np.isfinite(row["contact_fraction"][1].item())   # recorded as computed


def test_a_solve_that_raises_is_recorded_and_the_others_kept(monkeypatch, tmp_path):
    """An arithmetic error of the solver in one realisation: the chunk is redone row by row,
    the raising row is recorded as failed (status Status.EXCEPTION), the others are the
    numbers of a normal run, and the record survives a resume from checkpoints."""
    from mdrflash.surface import realisation_rng, self_affine_profile
    c = small(surface__hurst=[1.5], axes__vbar=[0.3], axes__Fbar=[5.0], surface__realisations=4)
    normal = sw.run_sweep(c, progress=False)
    bad = self_affine_profile(256, 2e-6, 1e-6, 1.5, rng=realisation_rng(7, 2))
    real = mdrflash.solver.slide

    def slide_raising(profile, *args, **kw):
        z = np.asarray(profile)
        if (z.ndim == 2 and any(np.array_equal(row, bad) for row in z)) or \
                (z.ndim == 1 and np.array_equal(z, bad)):
            raise ZeroDivisionError("float division by zero")
        return real(profile, *args, **kw)

    monkeypatch.setattr(mdrflash.solver, "slide", slide_raising)
    out = str(tmp_path / "e.nc")
    for run in range(2):           # computed, then reused from the checkpoints
        ds = sw.run_sweep(c, out, keep_chunks=True, progress=False)
        assert ds.attrs["chunks_reused"] == run
        row = ds.isel(hurst=0, vbar=0, Fbar=0)
        assert list(row["status"].values[[2]]) == [Status.EXCEPTION]
        assert not bool(row["converged"][2]) and np.isnan(row["mu"][2].item())
        assert ds.attrs["n_exceptions"] == 1
        assert json.loads(ds.attrs["exceptions"])[0]["realisation"] == 2
        keep = [0, 1, 3]
        for name in ("mu", "dT_flash", "status", "iterations"):
            np.testing.assert_array_equal(row[name].values[keep],
                                          normal[name].isel(hurst=0, vbar=0, Fbar=0).values[keep])


# ------------------------------------------------------------------------------ checkpoints

def test_resume_reuses_every_chunk_and_rejects_a_changed_config(small_serial, tmp_path):
    out = str(tmp_path / "r.nc")
    first = sw.run_sweep(small(), out, chunk_realisations=3, keep_chunks=True, progress=False)
    chunk_dir = os.path.join(out + ".chunks", "sweep")
    files = sorted(f for f in os.listdir(chunk_dir) if f.endswith(".npz"))
    assert len(files) == 12 * 2 and first.attrs["chunks_computed"] == 24
    again = sw.run_sweep(small(), out, chunk_realisations=3, keep_chunks=True, progress=False)
    assert (again.attrs["chunks_computed"], again.attrs["chunks_reused"]) == (0, 24)
    assert_same_results(small_serial, again)
    with pytest.raises(ParameterError, match="different sweep configuration"):
        sw.run_sweep(small(surface__seed=8), out, chunk_realisations=3, progress=False)
    with pytest.raises(ParameterError, match="different sweep configuration"):
        sw.run_sweep(small(), out, progress=False)          # other chunk layout
    fresh = sw.run_sweep(small(surface__seed=8), out, chunk_realisations=3, resume=False,
                         progress=False)
    assert fresh.attrs["chunks_reused"] == 0
    assert not os.path.exists(out + ".chunks")
    assert sw.open_results(out).attrs["seed"] == 8


def test_resume_refuses_checkpoints_of_other_solver_code(small_serial, tmp_path,
                                                          monkeypatch):
    """Checkpoints record the solver's source fingerprint (a hash of whole files); resuming
    them under other solver code is an error (it would mix the numbers of two solvers),
    --restart discards them."""
    import hashlib

    from mdrflash import provenance as prov
    out = str(tmp_path / "f.nc")
    first = sw.run_sweep(small(), out, chunk_realisations=3, keep_chunks=True, progress=False)
    h = hashlib.sha256()
    root = os.path.dirname(prov.__file__)
    assert "sweep/task.py" in prov.SOLVER_FILES and "kernels.py" in prov.SOLVER_FILES
    for name in prov.SOLVER_FILES:
        h.update(name.encode())
        with open(os.path.join(root, name), "rb") as fh:
            h.update(fh.read())
    assert first.attrs["solver_fingerprint"] == h.hexdigest() == prov.solver_fingerprint()
    with open(os.path.join(out + ".chunks", "sweep", "manifest.json")) as fh:
        assert json.load(fh)["solver_fingerprint"] == h.hexdigest()
    monkeypatch.setattr(prov, "solver_fingerprint", lambda: "0" * 64)
    with pytest.raises(ParameterError, match="other solver code"):
        sw.run_sweep(small(), out, chunk_realisations=3, progress=False)
    fresh = sw.run_sweep(small(), out, chunk_realisations=3, resume=False, progress=False)
    assert fresh.attrs["chunks_reused"] == 0 and fresh.attrs["solver_fingerprint"] == "0" * 64
    fresh.attrs["solver_fingerprint"] = small_serial.attrs["solver_fingerprint"]
    assert_same_results(small_serial, fresh)


CHUNKS_BEFORE = 3


def _interrupt(tmp_path, sig, chunks_before=CHUNKS_BEFORE):
    """Start the serial sweep in a subprocess that blocks once ``chunks_before`` chunks are
    checkpointed (before it solves the next one) and says so on stdout; then send ``sig``.
    Return (out path, chunk dir, return code, stderr)."""
    cfg = write_toml(tmp_path / "small.toml", SMALL)
    out = str(tmp_path / "x.nc")
    chunk_dir = os.path.join(out + ".chunks", "sweep")
    proc = subprocess.Popen([sys.executable, HELPER, cfg, out, str(chunks_before),
                             "--chunk-realisations", "3"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=str(tmp_path))
    try:
        line = proc.stdout.readline()            # blocks until the helper is parked
        assert line.strip() == b"blocked", (line, proc.communicate())
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=600)  # a hang guard
    finally:
        if proc.poll() is None:
            proc.kill()
    return out, chunk_dir, proc.returncode, err.decode()


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT, signal.SIGTERM],
                         ids=["SIGKILL", "SIGINT", "SIGTERM"])
def test_interrupted_sweep_resumes_without_recomputing(small_serial, tmp_path, sig):
    out, chunk_dir, rc, err = _interrupt(tmp_path, sig)
    if sig != signal.SIGKILL:                               # Ctrl-C, or a batch system
        assert rc == 130 and "interrupted" in err
    else:
        assert rc == -signal.SIGKILL
    assert not os.path.exists(out)                          # no final (or partial) file
    left = sorted(os.listdir(chunk_dir))
    assert not [f for f in left if ".tmp" in f] or sig == signal.SIGKILL
    chunks = [f for f in left if f.endswith(".npz")]
    assert len(chunks) == CHUNKS_BEFORE, chunks             # interrupted mid-run
    stamps = {f: os.stat(os.path.join(chunk_dir, f)).st_mtime_ns for f in chunks}
    for f in chunks:                                        # every checkpoint is complete
        with np.load(os.path.join(chunk_dir, f), allow_pickle=False) as z:
            assert z["mu"].shape == (3,)
    resumed = sw.run_sweep(small(), out, chunk_realisations=3, keep_chunks=True, progress=False)
    assert resumed.attrs["chunks_reused"] == len(chunks)
    assert resumed.attrs["chunks_computed"] == 24 - len(chunks)
    for f, t in stamps.items():                             # finished chunks not rewritten
        assert os.stat(os.path.join(chunk_dir, f)).st_mtime_ns == t
    assert_same_results(small_serial, resumed)
    assert_same_results(small_serial, sw.open_results(out))


def test_progress_bar_shows_rate_and_eta(capsys):
    sw.run_sweep(small(surface__hurst=[1.5]), progress="always")
    err = capsys.readouterr().err
    assert re.search(r"36/36 \[\d\d:\d\d<\d\d:\d\d, +[\d.]+solve/s\]", err), err
    sw.run_sweep(small(surface__hurst=[1.5]), progress=False)
    assert capsys.readouterr().err == ""


# ------------------------------------------------------------------------------ multi-sweep

def test_run_sweeps_writes_one_group_per_sweep(tmp_path):
    a = small(surface__hurst=[0.3])
    b = dataclasses.replace(small(axes__Fbar=[0.5]), name="cut")
    out = tmp_path / "multi.nc"
    res = sw.run_sweeps([a, b], out, workers=2, progress=False)
    assert sw.result_groups(out) == ["sweep", "cut"]
    for name, ds in res.items():
        assert_same_results(ds, sw.open_results(out, group=name))
        assert_same_results(ds, sw.run_sweep({"sweep": a, "cut": b}[name], progress=False))


# ------------------------------------------------------------------------------ CLI

def test_cli_sweep_then_fit(tmp_path, capsys):
    cfg = write_toml(tmp_path / "c.toml", SMALL)
    out = str(tmp_path / "c.nc")
    assert main(["sweep", cfg, "--out", out, "--workers", "1", "--no-progress", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["sweeps"]["sweep"]["n_solves"] == 72
    assert summary["sweeps"]["sweep"]["chunks_computed"] == 12
    assert main(["fit", out, "--var", "dT_flash", "--along", "vbar", "--at", "Fbar=5",
                 "--n-boot", "200", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    rows = res["fits"][""]
    assert [r["hurst"] for r in rows] == [0.3, 1.5]
    ds = sw.open_results(out)
    direct = fit_dataset(ds, "dT_flash", "vbar", at={"Fbar": 5.0}, n_boot=200)
    for r, e in zip(rows, direct["exponent"].values):
        assert r["exponent"] == pytest.approx(e, rel=1e-12)
        assert r["exponent"] > 0.5                  # flash temperature rises with speed
    assert "paper_beta_T" in rows[0] and "provenance" in res
    assert main(["fit", out, "--var", "dT_flash", "--along", "vbar", "--at", "Fbar=5"]) == 0
    text = capsys.readouterr().out
    assert "hurst=0.3" in text and "±" in text and "paper beta_T" in text


@pytest.mark.parametrize("argv, message", [
    (["sweep", "missing.toml", "--out", "x.nc"], "not found"),
    (["sweep", "{cfg}", "--out", "x.nc", "--workers", "0"], "--workers must be >= 1"),
    (["sweep", "{cfg}", "--out", "x.nc", "--only", "nope"], "no such sweep"),
    (["sweep", "{cfg}"], "--out"),
    (["fit", "missing.nc", "--var", "mu", "--along", "vbar"], "not found"),
])
def test_cli_bad_input_exits_2(tmp_path, capsys, monkeypatch, argv, message):
    cfg = write_toml(tmp_path / "c.toml", SMALL)
    argv = [a.replace("{cfg}", cfg) for a in argv]
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_cli_fit_bad_selection_exits_2(tmp_path, capsys):
    out = str(tmp_path / "s.nc")
    sw.run_sweep(small(surface__hurst=[1.5]), out, progress=False)
    for argv, message in [(["--var", "heat", "--along", "vbar"], "no variable 'heat'"),
                          (["--var", "mu", "--along", "vbar", "--at", "Fbar=0.7"], "not on the grid"),
                          (["--var", "mu", "--along", "hurst"], "hurst has 1 value"),
                          (["--var", "mu", "--along", "vbar", "--at", "Fbar"], "DIM=VALUE")]:
        assert main(["fit", out, *argv]) == 2
        assert message in capsys.readouterr().err


def _descendants(pid):
    """PIDs of all descendants of ``pid`` (Linux /proc)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as fh:
                    kids = [int(k) for k in fh.read().split()]
                out += kids
                todo += kids
        except OSError:
            continue
    return out


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_killed_process_pool_sweep_resumes(tmp_path):
    """SIGKILL of ``mdrflash sweep --workers 2`` (real solves, no delay): the workers exit,
    the checkpoints are complete, and the resumed result equals an uninterrupted run."""
    d = copy.deepcopy(SMALL)
    d["surface"].update(n=2048, hurst=[-0.5, 0.7], realisations=160)
    d["axes"].update(vbar=[1.0, 3.0, 10.0], Fbar=[5.0])
    cfg = write_toml(tmp_path / "pool.toml", d)
    out = str(tmp_path / "pool.nc")
    chunk_dir = os.path.join(out + ".chunks", "sweep")
    proc = subprocess.Popen([sys.executable, "-m", "mdrflash.cli", "sweep", cfg, "--out", out,
                             "--workers", "2", "--chunk-realisations", "10", "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # the limits below are hang guards, not timings: a loaded machine with a fresh numba
    # cache compiles the kernels in each pool worker before the first checkpoint
    t0, kids = time.monotonic(), []
    while time.monotonic() - t0 < 600:
        kids = _descendants(proc.pid) or kids
        if os.path.isdir(chunk_dir) and sum(f.endswith(".npz") for f in os.listdir(chunk_dir)):
            break
        time.sleep(0.01)
    proc.kill()
    proc.wait(30)
    assert kids, "the pool's worker processes were not seen"
    deadline = time.monotonic() + 120
    while any(_alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(k) for k in kids), "orphaned worker processes"
    chunks = [f for f in os.listdir(chunk_dir) if f.endswith(".npz")]
    assert 1 <= len(chunks) < 96 and not os.path.exists(out)
    config = sw.SweepConfig.from_dict(d)
    resumed = sw.run_sweep(config, out, workers=2, chunk_realisations=10, progress=False)
    assert resumed.attrs["chunks_reused"] == len(chunks)
    assert resumed.attrs["chunks_computed"] == 96 - len(chunks)
    assert_same_results(sw.run_sweep(config, progress=False), resumed)


def test_profile_stacks_are_reused_bit_for_bit_and_bounded(monkeypatch):
    """A task's realisations come from a per-process cache keyed by the surface parameters
    and the range: equal to :func:`profile_of` row by row bit for bit, read-only, shared by
    points that differ only in v̄/F̄ (the paper set's 256 map points solve one stack), not by
    points with another H or range, and at most PROFILE_CACHE_SIZE stacks are kept."""
    from mdrflash.sweep import task
    monkeypatch.setattr(task, "_cache", type(task._cache)())
    cfg = sw.SweepConfig.from_dict(SMALL)
    pts = [p for _, p in cfg.points()]
    a = task.profiles_of(pts[0], 1, 4)
    assert a.shape == (3, 256) and not a.flags.writeable
    for j, r in enumerate(range(1, 4)):
        assert np.array_equal(a[j], task.profile_of(pts[0], r))
    same_surface = [p for p in pts if p["hurst"] == pts[0]["hurst"] and p is not pts[0]]
    assert all(task.profiles_of(p, 1, 4) is a for p in same_surface)
    other_h = next(p for p in pts if p["hurst"] != pts[0]["hurst"])
    assert task.profiles_of(other_h, 1, 4) is not a
    assert task.profiles_of(pts[0], 1, 3) is not a
    for r0 in range(task.PROFILE_CACHE_SIZE + 2):
        task.profiles_of(pts[0], r0, r0 + 1)
    assert len(task._cache) == task.PROFILE_CACHE_SIZE
    # a chunk solved from a fresh cache and from a warm one: the same numbers
    monkeypatch.setattr(task, "_cache", type(task._cache)())
    cold = task.solve_chunk(pts[1], 0, 3)
    warm = task.solve_chunk(pts[1], 0, 3)
    for name in task.VARIABLES:
        assert np.array_equal(cold[name], warm[name], equal_nan=True), name


def test_retained_memory_reuses_the_pages_of_freed_site_arrays():
    """After :func:`mdrflash.memory.retain_freed_memory` (called by the pool workers and the
    command) a freed batch of site arrays is reused without new pages: counted as minor page
    faults (not timed). A fresh process, so that the setting is off before."""
    code = """
import resource, numpy as np
from mdrflash.memory import retain_freed_memory
def faults():
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    a = [np.ones((200, 5000)) for _ in range(6)]
    del a
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
faults()
off = faults()
ok = retain_freed_memory()
faults()
on = faults()
print(ok, off, on)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout.split()
    ok, off, on = out[0] == "True", int(out[1]), int(out[2])
    if not sys.platform.startswith("linux"):
        assert not ok
        return
    pages = 6 * 200 * 5000 * 8 // 4096
    assert ok
    assert off >= pages // 8  # without: glibc trims the freed top of its heap (~1/4 here)
    assert on <= pages // 100  # with: every page reused
