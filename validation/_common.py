"""Shared helpers of the validation scripts (a helper module, not a script).

* The paper's set-up, grids and sweeps come from :mod:`mdrflash.paper`.
* :func:`sweep`: :func:`mdrflash.sweep.run_sweep` with an in-process cache (several scripts
  share one grid) and an on-disk cache in ``workdir`` (a finished sweep file with the same
  configuration hash is read back, an interrupted one resumes from its checkpoints).
* Masks over realisations: a solve is *usable* (:func:`mdrflash.status.usable`) when it
  converged or when its target force lay inside a force jump (:doc:`/model/chain`) or a thermal
  force jump (a grazing site without a self-consistent contact state between two states) and
  the nearest state returned is within ``USABLE_FORCE_RTOL`` of the target: a real steady
  state at a slightly different force. It has *failed* otherwise (iteration limit, no
  self-consistent contact state or temperature, solver exception, or a jump state too far
  off). Failures are counted and shown at every point, never dropped silently.
* :func:`check` / :func:`finding`: the entries of a script's ``checks`` and ``findings``.
* :func:`save_png`: figures with provenance in the PNG metadata.
* Schemes (:doc:`/model/chain` ``paper``, §8 ``continuum``): :data:`SCHEMES`, :func:`suffix` (the
  continuum's names and keys end in ``_continuum``, the paper scheme's keep theirs),
  :func:`tag` (``"[paper] "``, the prefix of every label, caption and table that holds a
  number of one scheme), :func:`scheme_of` (the scheme of a sweep dataset) and
  :func:`contact_length_fraction` (the contact set's measure over the length, ``L_c/L``: the
  paper scheme's ``N_c/N``, the continuum's measure of its contact parts).
"""

import argparse
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from mdrflash import io, status
from mdrflash.provenance import git_commit, package_version, provenance, solver_fingerprint

_CACHE = {}

#: the two discretisation schemes, the reproduction first
SCHEMES = ("paper", "continuum")
#: what each scheme is, in words (report text)
SCHEME_TEXT = {"paper": "the paper's site discretisation (:doc:`/model/chain`; the reproduction)",
               "continuum": "the continuum-consistent scheme (:doc:`/model/continuum`: exact between the "
                            "sites)"}


def suffix(scheme):
    """``""`` for the paper scheme, ``"_continuum"`` for the continuum (names, keys)."""
    return "" if scheme == "paper" else f"_{scheme}"


def tag(scheme):
    """The label prefix of a number of ``scheme``: ``"[paper] "`` or ``"[continuum] "``."""
    return f"[{scheme}] "


def scheme_of(ds):
    """The scheme of a sweep dataset (its stored configuration; ``"paper"`` if absent)."""
    import json
    cfg = json.loads(ds.attrs.get("config", "{}"))
    sch = cfg.get("solver", {}).get("scheme", "paper")
    return sch if isinstance(sch, str) else "+".join(sch)


def contact_length_fraction(ds):
    """``L_c/L``: the measure of the contact set over the profile length (dimensionless; the
    paper scheme's ``N_c dx/(N dx) = N_c/N``, the continuum's Σ of its contact parts)."""
    import json
    cfg = json.loads(ds.attrs["config"])
    length = cfg["surface"]["n"] * cfg["surface"]["dx"]
    out = ds["contact_length"] / length
    out.attrs = {"units": "1", "long_name": "contact length over profile length L_c/L"}
    return out


# ---------------------------------------------------------------------------------------------
# sweeps
# ---------------------------------------------------------------------------------------------

def sweep(config, *, workdir=None, workers=None):
    """Run (or fetch) one sweep; returns its xarray.Dataset.

    Cached in memory by the configuration hash. With ``workdir`` the sweep is written to
    ``<workdir>/<name>.nc`` (checkpointed while it runs) and an existing file with the same
    hash is read back instead of recomputed, provided the solver code is unchanged
    (``<name>.nc.code`` holds :func:`code_fingerprint`); otherwise the sweep and any
    checkpoints are recomputed.

    If the solver raises an arithmetic error inside a batch (a solver bug; the report lists
    it), the sweep is redone point by point with :func:`mdrflash.sweep.solve_chunk` per
    realisation, and a solve that raises is recorded as failed with status
    ``Status.EXCEPTION`` (counted in ``attrs["n_exceptions"]``).
    """
    from mdrflash.sweep import open_results, run_sweep
    key = config.config_hash()
    out = None
    if workdir is not None:
        Path(workdir).mkdir(parents=True, exist_ok=True)
        out = Path(workdir) / f"{config.name}.nc"
    code = code_fingerprint()
    if key in _CACHE:
        if out is not None and not out.exists():  # computed earlier without this workdir
            io.write_netcdf(out, _CACHE[key])
            _code_file(out).write_text(code)
        return _CACHE[key]
    resume = False
    if out is not None:
        same_code = _code_file(out).exists() and _code_file(out).read_text() == code
        if out.exists() and same_code:
            ds = open_results(out)
            if ds.attrs.get("config_hash") == key:
                _CACHE[key] = ds
                return ds
        resume = same_code  # checkpoints of an interrupted run with the same solver code
        _code_file(out).write_text(code)
    t = time.perf_counter()
    try:
        ds = run_sweep(config, out, workers=workers, progress=False, resume=resume)
        ds.attrs["seconds"] = time.perf_counter() - t
    except ArithmeticError as exc:
        ds = _sweep_by_rows(config, exc)
        ds.attrs["seconds"] = time.perf_counter() - t
        if out is not None:
            io.write_netcdf(out, ds)
            shutil.rmtree(f"{out}.chunks", ignore_errors=True)  # the crashed run's checkpoints
    _CACHE[key] = ds
    return ds


def code_fingerprint():
    """The solver's source fingerprint (:func:`mdrflash.provenance.solver_fingerprint`)."""
    return solver_fingerprint()


def _code_file(out):
    return Path(out).with_name(Path(out).name + ".code")


def _sweep_by_rows(config, exc):
    """Serial fallback of :func:`sweep`: every point, a solve that raises is recorded failed."""
    from mdrflash.sweep import VARIABLES, solve_chunk
    from mdrflash.sweep.dataset import build_dataset
    from mdrflash.sweep.task import FILL
    arrays = {name: np.full(config.shape, FILL[d], dtype=d)
              for name, (d, _, _) in VARIABLES.items()}
    messages = []
    for idx, params in config.points():
        try:
            blocks = [(0, solve_chunk(params, 0, config.realisations))]
        except ArithmeticError:
            blocks = []
            for r in range(config.realisations):
                try:
                    blocks.append((r, solve_chunk(params, r, r + 1)))
                except ArithmeticError as e:
                    arrays["status"][idx + (r,)] = int(status.Status.EXCEPTION)
                    arrays["converged"][idx + (r,)] = False
                    messages.append({"point": {k: params[k] for k in config.axes},
                                     "realisation": r, "error": f"{type(e).__name__}: {e}"})
        for r0, res in blocks:
            m = len(res["mu"])
            for name in VARIABLES:
                arrays[name][idx + (slice(r0, r0 + m),)] = res[name]
    return build_dataset(config, arrays, errors=messages,
                         run_attrs={"fallback_reason": f"{type(exc).__name__}: {exc}"},
                         run_provenance=({"executor": "serial fallback (validation)"}, {}))


def clear_cache():
    """Forget the in-memory sweeps (the on-disk ones stay)."""
    _CACHE.clear()


def usable(ds):
    """Solves to average over (:func:`mdrflash.status.usable` of a sweep dataset)."""
    return status.usable(ds["status"], ds["force_residual"])


def failed(ds):
    """Solves without a usable state at the target: no self-consistent state (NaN observables:
    iteration limit, no consistent contact state or temperature, solver exception) or a jump
    state more than ``USABLE_FORCE_RTOL`` off the target force."""
    return ~usable(ds)


def off_target(ds):
    """Flagged jump states more than ``USABLE_FORCE_RTOL`` off the target force (excluded)."""
    return status.is_jump(ds["status"]) & ~usable(ds)


def jump(ds):
    """Flagged (thermal) force-jump states kept in the means (within ``USABLE_FORCE_RTOL``;
    jump states that met the solver's own tolerance count as converged)."""
    return status.is_jump(ds["status"]) & ~ds["converged"].astype(bool) & usable(ds)


def point_stats(ds):
    """Per point: ``n_usable``; ``failed_fraction`` (excluded: no state, or off target), of it
    ``off_target_fraction``; kept flagged states ``force_jump_fraction`` (both kinds), of them
    ``thermal_jump_fraction``; ``max_abs_force_residual`` of the kept flagged states."""
    import xarray as xr
    R = ds.sizes["realisation"]
    fj = jump(ds)
    res = abs(ds["force_residual"]).where(fj)
    thermal = fj & (ds["status"] == status.Status.THERMAL_FORCE_JUMP)
    return xr.Dataset({
        "n_usable": usable(ds).sum("realisation").astype(np.int32),
        "failed_fraction": failed(ds).sum("realisation") / R,
        "off_target_fraction": off_target(ds).sum("realisation") / R,
        "force_jump_fraction": fj.sum("realisation") / R,
        "thermal_jump_fraction": thermal.sum("realisation") / R,
        "max_abs_force_residual": res.max("realisation").fillna(0.0),
    })


def paired_ratio(a, b, ok):
    """Mean over realisations of ``a/b`` where ``ok`` (paired), its standard error and count."""
    r = (a / b).where(ok)
    n = ok.sum("realisation")
    return r.mean("realisation"), r.std("realisation", ddof=1) / np.sqrt(n), n


# ---------------------------------------------------------------------------------------------
# checks, findings
# ---------------------------------------------------------------------------------------------

def check(name, label, value, tolerance, passed, *, criterion="", detail="", digits=4,
          headline=False, source=""):
    """One check of a script: a property the model must have, with its tolerance.

    Parameters
    ----------
    name : str
        Identifier (unique within the script).
    label : str
        What is checked, in words.
    value : float
        The measured number.
    tolerance : float
        The tolerance (its meaning is ``criterion``).
    passed : bool
        Whether ``value`` meets ``criterion``.
    criterion : str
        The condition, e.g. ``"|value - 1| <= tol"``.
    detail : str
        Why this tolerance; what the number is.
    digits : int
        Significant digits shown in the report.
    headline : bool
        Shown on the report's first screen.
    source : str
        Data file/variable the value is computed from.
    """
    return {"name": name, "label": label, "value": float(value), "tolerance": float(tolerance),
            "criterion": criterion, "passed": bool(passed), "detail": detail, "digits": digits,
            "headline": bool(headline), "source": source}


def finding(name, label, value, *, unit="", detail="", digits=4, headline=False, source=""):
    """An informative number (no pass/fail), e.g. a difference from the paper's fits."""
    value = int(value) if isinstance(value, (int, np.integer)) else float(value)
    return {"name": name, "label": label, "value": value, "unit": unit, "detail": detail,
            "digits": digits, "headline": bool(headline), "source": source}


def table(caption, columns, rows):
    """A table for the report and a CSV file."""
    return {"caption": caption, "columns": list(columns), "rows": [list(r) for r in rows]}


def fmt(value, digits=4):
    """The number as the report prints it (``digits`` significant digits; NaN as ``nan``)."""
    if value is None:
        return "–"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, str):
        return value
    v = float(value)
    if not math.isfinite(v):
        return "nan"
    if v == 0.0:
        return "0"
    v = float(f"{v:.{max(digits - 1, 0)}e}")  # round to `digits` significant digits first
    mag = math.floor(math.log10(abs(v)))
    if -3 <= mag < 5:
        dec = max(digits - 1 - mag, 0)
        return f"{v:.{dec}f}"
    return f"{v:.{max(digits - 1, 0)}e}"


# ---------------------------------------------------------------------------------------------
# states, figures
# ---------------------------------------------------------------------------------------------

def chain_state(z, dx, res, **params):
    """A 1D chain state for a ``.vtu`` line mesh: arrays [SI] and the parameters."""
    n = len(z)
    return {"x": np.arange(n) * dx, "z": np.asarray(z, float), "w": res.w, "f": res.f,
            "p": res.p, "T": res.T if res.T is not None else np.full(n, np.nan),
            "contact": res.contact.astype(np.int8),
            "indentation": np.asarray(z, float) + (res.indentation if math.isfinite(res.indentation) else 0.0),
            "parameters": {**params, "mu": res.mu, "contact_fraction": res.contact_fraction,
                           "dT_mean": res.dT_mean, "dT_flash": res.dT_flash,
                           "converged": res.converged, "status": res.status.label,
                           "status_message": res.status_message}}


def provenance_of(result):
    """Provenance dict of a script result (version, commit, command, parameters, timings)."""
    return provenance({"script": result.get("name"), "quick": result.get("quick"),
                       **result.get("parameters", {})}, result.get("timings", {}))


def pyplot():
    """``matplotlib.pyplot`` on the off-screen Agg backend (the report writes PNG files)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


#: log axes spanning more decades than this are drawn without minor ticks (their tick
#: layout is most of matplotlib's drawing time on the report's multi-panel figures)
MINOR_TICK_DECADES = 2.5


def lighten_ticks(fig):
    """Turn the minor ticks off on every log axis of ``fig`` spanning more than
    :data:`MINOR_TICK_DECADES` decades (measured: ~4× faster to draw an 8-panel figure)."""
    for ax in fig.axes:
        for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            lo, hi = sorted(lim)
            if axis.get_scale() == "log" and lo > 0 and math.log10(hi / lo) > MINOR_TICK_DECADES:
                axis.set_minor_locator(_null_locator())


def _null_locator():
    from matplotlib.ticker import NullLocator
    return NullLocator()


def save_png(fig, path, result, title=""):
    """Stamp a matplotlib figure (:func:`stamp`), lighten its ticks (:func:`lighten_ticks`),
    save it as PNG with provenance in its metadata, close it."""
    import matplotlib.pyplot as plt
    stamp(fig, result)
    lighten_ticks(fig)
    prov = provenance_of(result)
    meta = {"Title": title or result.get("title", ""), "Author": "mdrflash validation",
            "Software": f"mdrflash {prov['version']} (commit {prov['git_commit']})",
            "Source": result.get("name", ""), "Creation Time": prov["created"],
            "Description": io.dumps(prov)}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, metadata=meta)
    plt.close(fig)
    return path


def same_limits(axs, x, y):
    """Give every axis of ``axs`` the cell-edge limits of a log-spaced grid ``x`` × ``y`` (maps
    drawn with ``pcolormesh(shading="nearest")`` side by side line up)."""
    def edges(a):
        a = np.asarray(a, float)
        if a.size < 2:
            return a[0] / 1.5, a[0] * 1.5
        return a[0] / np.sqrt(a[1] / a[0]), a[-1] * np.sqrt(a[-1] / a[-2])
    for ax in np.ravel(axs):
        ax.set_xlim(*edges(x))
        ax.set_ylim(*edges(y))


def stamp(fig, result):
    """A one-line provenance stamp at the figure's bottom edge."""
    mode = "quick" if result.get("quick") else "full"
    fig.text(0.995, 0.003, f"mdrflash {package_version()} · {git_commit()[:12]} · "
             f"{result.get('name')} ({mode})", ha="right", va="bottom", fontsize=6,
             color="0.45")


def script_main(module, argv=None):
    """``main()`` of a validation script: run, plot into ``--out``, print the checks."""
    p = argparse.ArgumentParser(prog=f"python -m validation.{getattr(module, 'NAME', 'script')}",
                                description=(module.__doc__ or "").splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer realisations and grid points")
    p.add_argument("--out", default=".", help="directory for the figures (default: .)")
    p.add_argument("--workers", type=int, default=None, help="process-pool size of the sweeps")
    args = p.parse_args(argv)
    res = module.run(quick=args.quick, workdir=Path(args.out) / "sweeps", workers=args.workers)
    figs = module.plot(res, args.out)
    for c in res["checks"]:
        print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['label']}: {fmt(c['value'], c['digits'])}"
              f"  ({c['criterion']}, tol {fmt(c['tolerance'], 3)})")
    for f in res["findings"]:
        print(f"INFO  {f['label']}: {fmt(f['value'], f['digits'])} {f['unit']}")
    for f in figs:
        print(f"figure: {f['file']}")
    return 0 if all(c["passed"] for c in res["checks"]) else 1


def finish(result, t0):
    """Fill the common keys of a script result and its total wall time."""
    result.setdefault("findings", [])
    result.setdefault("tables", {})
    result.setdefault("data", {})
    result.setdefault("states", {})
    result.setdefault("fields", {})
    result.setdefault("timings", {})
    result["timings"]["run_s"] = time.perf_counter() - t0
    return result


def eprint(*a):
    print(*a, file=sys.stderr, flush=True)
