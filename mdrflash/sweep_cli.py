"""``mdrflash sweep`` and ``mdrflash fit``: registered into the main CLI by :func:`register`.

Bad input raises :class:`~mdrflash.errors.ParameterError` (the CLI prints one line on stderr
and exits with 2).
"""

import json
import logging
import math
import os
import sys

from . import io
from .errors import ParameterError


def register(subparsers):
    """Add the ``sweep`` and ``fit`` sub-commands to the main parser's ``subparsers``."""
    s = subparsers.add_parser(
        "sweep", help="run a sweep (TOML) over realisations x parameters into a NetCDF file",
        description="Run every point x realisation of a TOML sweep file; finished chunks are "
                    "checkpointed in OUT.chunks/ so an interrupted run resumes where it stopped.")
    s.add_argument("config", help="sweep definition (.toml), one sweep or several [[sweep]]")
    s.add_argument("--out", required=True, help="results file (.nc), written atomically")
    s.add_argument("--scheduler", metavar="ADDR|local",
                   help="run on a Dask cluster: a scheduler address, or 'local' to start a "
                        "LocalCluster (default: a local process pool)")
    s.add_argument("--workers", type=int, default=None,
                   help="local processes / LocalCluster workers (default: os.cpu_count(); "
                        "1 runs serially in this process)")
    s.add_argument("--chunk-realisations", type=int, default=None, metavar="K",
                   help="realisations per task (default: all realisations of a point)")
    s.add_argument("--restart", action="store_true",
                   help="discard existing checkpoints of OUT instead of resuming")
    s.add_argument("--keep-chunks", action="store_true",
                   help="keep OUT.chunks/ after the final file is written")
    s.add_argument("--only", action="append", metavar="NAME",
                   help="run only the named [[sweep]] (repeatable)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--progress", action="store_true",
                   help="show the progress bar even when stderr is not a terminal")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    s.set_defaults(func=_cmd_sweep)

    f = subparsers.add_parser(
        "fit", help="power-law exponents (Eq. 57) of a sweep result, with bootstrap errors",
        description="Fit mean(VAR) ~ A X^b over realisations along one axis, at every value "
                    "of the remaining axes (e.g. per hurst).")
    f.add_argument("results", help="results file written by 'mdrflash sweep'")
    f.add_argument("--var", required=True, help="variable, e.g. dT_flash or contact_fraction")
    f.add_argument("--along", required=True, help="axis used as x, e.g. vbar or Fbar")
    f.add_argument("--min", type=float, default=None, dest="xmin", help="smallest x fitted")
    f.add_argument("--max", type=float, default=None, dest="xmax", help="largest x fitted")
    f.add_argument("--at", action="append", default=[], metavar="DIM=VALUE",
                   help="select a value of another axis first (repeatable), e.g. Fbar=0.5")
    f.add_argument("--group", action="append", metavar="NAME",
                   help="sweep group of a multi-sweep file (default: every group having the "
                        "axis; repeatable)")
    f.add_argument("--n-boot", type=int, default=1000, help="bootstrap replicates (default 1000)")
    f.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    f.add_argument("--mask", choices=("failed", "nonconverged", "none"), default="failed",
                   help="solves treated as missing: failed (default; keeps force-jump states "
                        "whose force is off target by their force_residual), nonconverged "
                        "(every converged = False), none")
    f.add_argument("--omit-nan", action="store_true",
                   help="average over the finite realisations only (biased where failures "
                        "are not random); default: a point with a missing solve is excluded")
    f.add_argument("--json", action="store_true", help="print one JSON object")
    f.set_defaults(func=_cmd_fit)


def _setup_logging():
    logger = logging.getLogger("mdrflash.sweep")
    if not any(getattr(h, "_mdrflash_cli", False) for h in logger.handlers):
        h = logging.StreamHandler(sys.stderr)
        h.setFormatter(logging.Formatter("mdrflash sweep: %(message)s"))
        h._mdrflash_cli = True
        logger.addHandler(h)
    logger.setLevel(logging.INFO)


def _cmd_sweep(args):
    from .sweep import run_sweep, run_sweeps, sweeps_from_dict
    from .sweep.config import is_multi, read_toml
    from .sweep.executors import sigterm_as_interrupt
    d = read_toml(args.config)
    multi = is_multi(d)
    configs = sweeps_from_dict(d)
    if args.only:
        names = [c.name for c in configs]
        unknown = [n for n in args.only if n not in names]
        if unknown:
            raise ParameterError(f"--only {', '.join(unknown)}: no such sweep; sweeps are "
                                 f"{', '.join(names)}")
        configs = [c for c in configs if c.name in args.only]
    workers = args.workers
    if workers is not None and workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {workers}")
    if workers is None and args.scheduler is None:
        workers = os.cpu_count() or 1
    progress = "always" if args.progress else (False if args.no_progress else True)
    _setup_logging()
    kw = dict(workers=workers, scheduler=args.scheduler,
              chunk_realisations=args.chunk_realisations, progress=progress,
              resume=not args.restart, keep_chunks=args.keep_chunks)
    # SIGTERM (e.g. a batch system's time limit) stops like Ctrl-C: pool workers are
    # terminated and the finished chunks stay on disk for the next run
    with sigterm_as_interrupt():
        if len(configs) == 1 and not args.only and not multi:
            datasets = {configs[0].name: run_sweep(configs[0], args.out, **kw)}
        else:
            datasets = run_sweeps(configs, args.out, **kw)
    summary = {}
    for name, ds in datasets.items():
        prov = json.loads(ds.attrs["provenance"])
        summary[name] = {"dims": {str(k): int(v) for k, v in ds.sizes.items()},
                         "n_solves": int(ds.attrs["n_solves"]),
                         "n_nonconverged": int(ds.attrs["n_nonconverged"]),
                         "chunks_computed": int(ds.attrs["chunks_computed"]),
                         "chunks_reused": int(ds.attrs["chunks_reused"]),
                         "wall_s": prov["timings"]["wall_s"]}
    if args.json:
        print(io.dumps({"out": args.out, "sweeps": summary}))
    else:
        for name, d in summary.items():
            dims = " x ".join(f"{k} {v}" for k, v in d["dims"].items())
            print(f"{args.out}{'' if len(summary) == 1 and not multi else ':' + name}"
                  f": {dims}; {d['n_solves']} solves, {d['n_nonconverged']} not converged; "
                  f"{d['chunks_computed']} chunks computed, {d['chunks_reused']} reused; "
                  f"{d['wall_s']:.1f} s")
    return 0


def _parse_at(items):
    at = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"--at expects DIM=VALUE, got {item!r}")
        dim, value = item.split("=", 1)
        try:
            at[dim.strip()] = float(value)
        except ValueError:
            at[dim.strip()] = value.strip()
    return at


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _cmd_fit(args):
    from .fit import PAPER_EXPONENT_FOR, fit_dataset, paper_exponents
    from .sweep import open_results, result_groups
    if args.n_boot < 0:
        raise ParameterError(f"--n-boot must be >= 0, got {args.n_boot}")
    at = _parse_at(args.at)
    groups = result_groups(args.results)
    if args.group:
        missing = [g for g in args.group if g not in groups]
        if missing:
            raise ParameterError(f"--group {', '.join(missing)}: not in {args.results} "
                                 f"(groups: {', '.join(groups) or 'none'})")
        targets = list(args.group)
    else:
        targets = groups or [None]
    fits = {}
    for g in targets:
        ds = open_results(args.results, group=g)
        if g is not None and not args.group and (args.along not in ds.dims
                                                 or ds.sizes[args.along] < 2):
            continue  # e.g. the Fbar_cut group when fitting along vbar
        fits[g] = fit_dataset(ds, args.var, args.along, args.xmin, args.xmax, at=at,
                              n_boot=args.n_boot, seed=args.seed,
                              mask=args.mask,
                              nan_policy="omit" if args.omit_nan else "propagate")
    if not fits:
        raise ParameterError(f"no group of {args.results} has more than one {args.along} value")
    paper_key = PAPER_EXPONENT_FOR.get((args.var, args.along))
    records = {}
    for g, fds in fits.items():
        rows = []
        others = list(fds["exponent"].dims)
        for idx in _ndindex(fds, others):
            sub = fds.isel(idx)
            row = {d: _coord(sub[d].values) for d in others}
            for name in ("hurst",):
                if name not in row and name in sub.coords:
                    row[name] = _coord(sub[name].values)
            for f in ("exponent", "exponent_err", "ci_low", "ci_high", "prefactor", "xmin",
                      "xmax", "rms_log_residual"):
                row[f] = _num(sub[f].values)
            for f in ("n_points", "n_excluded", "n_boot"):
                row[f] = int(sub[f].values)
            if paper_key and "hurst" in row:
                row["paper_" + paper_key] = paper_exponents(row["hurst"])[paper_key]
            rows.append(row)
        records["" if g is None else g] = rows
    if args.json:
        from .provenance import provenance
        print(io.dumps({"results": args.results, "variable": args.var, "along": args.along,
                        "range": [args.xmin, args.xmax], "at": at, "n_boot": args.n_boot,
                        "mask": args.mask, "fits": records,
                        "provenance": provenance({"results": args.results, "var": args.var,
                                                  "along": args.along, "at": at,
                                                  "range": [args.xmin, args.xmax]})}))
        return 0
    rng = f"[{'-inf' if args.xmin is None else f'{args.xmin:g}'}, " \
          f"{'inf' if args.xmax is None else f'{args.xmax:g}'}]"
    print(f"# {args.results}: mean({args.var}) ~ {args.along}^b over {args.along} in {rng}"
          + (f" at {', '.join(f'{k}={v}' for k, v in at.items())}" if at else "")
          + f"; error = bootstrap std over realisations ({args.n_boot} replicates), "
            "CI = 95 % percentile")
    for g, rows in records.items():
        if g:
            print(f"## group {g}")
        for row in rows:
            label = " ".join(f"{k}={_fmt(v)}" for k, v in row.items()
                             if k not in _FIT_KEYS and not k.startswith("paper_")) or "-"
            b = row["exponent"]
            txt = "n/a (fewer than 2 points)" if b is None else \
                f"b = {b:.4f} ± {_fmt(row['exponent_err'])}  CI [{_fmt(row['ci_low'])}, " \
                f"{_fmt(row['ci_high'])}]"
            extra = f"  n={row['n_points']}" + (f" ({row['n_excluded']} excluded)"
                                                if row["n_excluded"] else "")
            if paper_key and "paper_" + paper_key in row:
                extra += f"  paper {paper_key} = {row['paper_' + paper_key]:.3g}"
            print(f"{label:>24s}  {txt}{extra}")
    return 0


_FIT_KEYS = ("exponent", "exponent_err", "ci_low", "ci_high", "prefactor", "xmin", "xmax",
             "rms_log_residual", "n_points", "n_excluded", "n_boot")


def _ndindex(ds, dims):
    import itertools
    for combo in itertools.product(*(range(ds.sizes[d]) for d in dims)):
        yield dict(zip(dims, combo))


def _coord(v):
    v = v.item() if hasattr(v, "item") else v
    return v if isinstance(v, str) else (float(v) if isinstance(v, float) else v)


def _fmt(v):
    if v is None:
        return "nan"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
