"""Command line interface: ``mdrflash surface | slide | demo | sweep | fit | report``.

Bad input exits with code 2 and one line on stderr (no traceback); a solve that does not
converge exits with code 3.

``mdrflash report`` only dispatches: the report is built by the validation scripts, which
ship beside this package (``validation/`` in a source checkout, installed as
``mdrflash_validation``) and import it; this package never imports them
(:func:`report_provider`).
"""

import argparse
import importlib
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

from .errors import ConvergenceError, ParameterError
from .io import dumps
from .material import DEFAULT_ACTIVATION, DEFAULT_T0

#: names of the validation package: in a source checkout, and as installed
REPORT_PROVIDERS = ("validation", "mdrflash_validation")
#: files that identify the validation package (checked before it is imported)
_PROVIDER_FILES = ("__init__.py", "_common.py", "report.py")


class Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as :class:`ParameterError` (the CLIs print one line
    on stderr and exit with code 2)."""

    def error(self, message):
        raise ParameterError(message)


def load_profile(path):
    """Heights [m] from ``.npy`` (1-D or 2-D) or a text file with one height per line."""
    try:
        if str(path).endswith(".npy"):
            return np.load(path, allow_pickle=False)
        return np.loadtxt(path, dtype=float, ndmin=1)
    except FileNotFoundError:
        raise ParameterError(f"--profile: file not found: {path}") from None
    except (OSError, ValueError) as exc:
        raise ParameterError(f"--profile: cannot read {path}: {exc}") from None


def _measured_options(s, what):
    """Options of a measured surface (``--topography`` / ``--from-topography``)."""
    s.add_argument("--unit", help=f"length unit of a {what} that states none (m, mm, um, nm, ...)")
    s.add_argument("--pixel-size", type=float, help="sample spacing of a file that states "
                   "none, in its unit")
    s.add_argument("--periodic", action="store_true", default=None,
                   help="the file holds one period of a periodic surface (no closing tilt)")
    s.add_argument("--detrend", choices=("tilt", "curvature"), default="tilt",
                   help="remove mean and tilt (default) or the least-squares parabola/quadric")


def _measured_kwargs(args):
    return dict(unit=args.unit, pixel_size=args.pixel_size, periodic=args.periodic,
                detrend=args.detrend)


def _cmd_surface(args):
    from .provenance import provenance
    t = time.perf_counter()
    if args.from_topography is not None:
        z, dx, params = _surface_from_topography(args)
    else:
        from .surface import self_affine_profile
        if args.rms_height is None or args.hurst is None or args.n is None or args.dx is None:
            raise ParameterError("give --n, --dx, --rms-height and --hurst (or --from-topography "
                                 "FILE)")
        z = self_affine_profile(args.n, args.dx, args.rms_height, args.hurst, seed=args.seed)
        dx = args.dx
        params = dict(n=args.n, dx=args.dx, rms_height=args.rms_height, hurst=args.hurst,
                      seed=args.seed)
    prov = provenance(params, {"seconds": time.perf_counter() - t})
    if args.out.endswith(".npy"):
        np.save(args.out, z)
        # .npy holds no metadata: provenance goes into a sidecar file
        with open(args.out + ".json", "w") as fh:
            fh.write(dumps(prov) + "\n")
    else:
        header = "mdrflash surface heights [m], one per line\n" + dumps(prov)
        np.savetxt(args.out, z, header=header)
    print(f"wrote {args.out}: n={len(z)}, dx={dx:g} m, rms_height={np.sqrt(np.mean(z * z)):g} m"
          f", seed={args.seed}", file=sys.stderr)
    return 0


def _surface_from_topography(args):
    """The MDR substitute of a map (--n, --dx, --seed) or the resampled line scan (--dx)."""
    from . import topography as tp
    if args.rms_height is not None or args.hurst is not None:
        raise ParameterError("--from-topography takes the spectrum from the file: do not give "
                             "--rms-height or --hurst")
    kw = _measured_kwargs(args)
    kind = tp.surface_kind(args.from_topography, dict(kw, reader="auto"))
    if kind == "map":
        if args.n is None or args.dx is None or args.seed is None:
            raise ParameterError("the MDR substitute of a 2-D map needs --n, --dx and --seed")
        p = tp.mdr_substitute_profile(args.from_topography, n=args.n, dx=args.dx,
                                      seed=args.seed, realisation=args.realisation,
                                      window=args.window, **kw)
    else:
        p = tp.read_profile(args.from_topography, dx=args.dx, **kw)
        if args.n is not None and args.n != p.n:
            raise ParameterError(f"--n {args.n}: the line scan has {p.n} sites at dx={p.dx:g} m")
    params = dict(source=args.from_topography, source_sha256=tp.file_sha256(args.from_topography),
                  kind=kind, n=p.n, dx=p.dx, seed=args.seed, realisation=args.realisation,
                  window=args.window, **kw, surface=p.info)
    return p.heights, p.dx, params


def _material_from_args(args):
    from .material import Material
    kw = {}
    if getattr(args, "lambda_star", None) is not None:
        kw["lambda_star"] = args.lambda_star
    if getattr(args, "lambda_elastomer", None) is not None:
        kw["lambda_elastomer"] = args.lambda_elastomer
    if getattr(args, "lambda_rigid", None) is not None:
        kw["lambda_rigid"] = args.lambda_rigid
    if getattr(args, "partition", None) is not None:
        kw["partition"] = args.partition
    if getattr(args, "diffusivity", None) is not None:
        kw["diffusivity"] = args.diffusivity
    if getattr(args, "wlf", None) is not None:
        kw.update(viscosity_law="wlf", wlf_c1=args.wlf[0], wlf_c2=args.wlf[1], T_ref=args.wlf[2])
    return Material(args.shear_modulus, args.viscosity, poisson=args.poisson, T0=args.T0,
                    activation=args.activation, **kw)


def _cmd_slide(args):
    from .solver import slide
    measured = None
    if args.topography is not None:
        from .topography import read_profile
        prof = read_profile(args.topography, dx=args.dx, line=args.line, **_measured_kwargs(args))
        z, dx, measured = prof.heights, prof.dx, prof.info
    else:
        if args.dx is None:
            raise ParameterError("--dx is required with --profile")
        if args.line is not None or args.unit is not None or args.pixel_size is not None or \
                args.periodic is not None or args.detrend != "tilt":
            raise ParameterError("--line, --unit, --pixel-size, --periodic and --detrend go "
                                 "with --topography, not --profile")
        z, dx = load_profile(args.profile), args.dx
    mat = _material_from_args(args)
    thermal_given = mat.lambda_star is not None
    if not args.isothermal and not thermal_given:
        raise ParameterError("give --isothermal or a thermal conductivity (--lambda-star LAM "
                             "or --lambda-elastomer LAM [--lambda-rigid LAM])")
    t = time.perf_counter()
    res = slide(z, dx, mat, velocity=args.velocity, vbar=args.vbar,
                normal_force=args.normal_force, Fbar=args.Fbar, indentation=args.indentation,
                isothermal=args.isothermal, power=args.power, elastic_term=args.elastic_term,
                scheme=args.scheme, conductance=args.conductance)
    seconds = time.perf_counter() - t
    rows = res if isinstance(res, list) else [res]
    if args.save is not None and len(rows) != 1:
        raise ParameterError(f"--save writes one state: give a 1-D profile, got {len(rows)} rows")
    for r in rows:
        if not r.converged:
            print(f"mdrflash: warning: {r.status_message}; "
                  f"force_residual={r.force_residual:.3e}", file=sys.stderr)
    # temperatures whenever a conductivity is given (with --isothermal: at fixed viscosity)
    keys = list(rows[0].JSON_KEYS) + (list(rows[0].THERMAL_KEYS) if thermal_given else [])
    keys += [k_ for k_ in ("contact_length", "energy_residual", "released_power", "scheme",
                           "conductance", "converged", "n_clipped") if k_ not in keys]
    from .provenance import provenance
    params = {k_: v for k_, v in vars(args).items() if k_ != "func"}
    if measured is not None:
        from .topography import file_sha256
        params.update(dx=dx, source_sha256=file_sha256(args.topography), surface=measured)
    prov = provenance(params, {"seconds": seconds})
    if args.save is not None:
        from .state import save_state
        saved = save_state(rows[0], args.save, parameters=params, timings={"seconds": seconds})
        print(f"wrote {saved}", file=sys.stderr)
    dicts = [dict({k_: getattr(r, k_) for k_ in keys}, status=r.status.label,
                  status_message=r.status_message, provenance=prov) for r in rows]
    for d, r in zip(dicts, rows):
        if r.T_contact is not None:
            # pointwise temperatures (continuum): the hottest part and its segment, the jumps
            hot = np.fmax(r.T_contact, r.T_free)
            d["free_jumps"] = r.free_jumps
            d["hottest_segment"] = (int(np.nanargmax(hot)) if np.any(np.isfinite(hot))
                                    else None)
            if args.sites:
                d["segments"] = {"T": r.T, "T_contact": r.T_contact, "T_free": r.T_free,
                                 "contact_heat": r.contact_heat,
                                 "contact_measure": r.contact_measure,
                                 "free_jump": r.free_jump, "grazing_length": r.grazing_length}
    if thermal_given and args.conductance == "peclet":
        # the contacts' peak on the streaming half-space (docs/model/heat-3d.md "The peak of a contact")
        from .conduction import flash_peak
        for d, r in zip(dicts, rows):
            d["dT_peak"] = None
            if r.T is not None and np.any(r.contact):
                try:
                    d["dT_peak"] = flash_peak(r)
                except ParameterError as exc:  # a contact beyond the peak's Pe range: say so, keep the state
                    print(f"mdrflash: note: no dT_peak: {exc}", file=sys.stderr)
    if args.json:
        print(dumps(dicts if isinstance(res, list) else dicts[0]))
    else:
        for i, d in enumerate(dicts):
            print(f"# realisation {i}" if len(dicts) > 1 else "# steady state")
            for k_, v in d.items():
                if k_ != "provenance":
                    print(f"{k_:>18s} = {v}")
        print(f"# mdrflash {prov['version']} commit {prov['git_commit']} {prov['created']}")
        print(f"# {seconds:.3f} s", file=sys.stderr)
    return 0


def _cmd_demo(args):
    from .demo import run_demo
    print(run_demo(quick=not args.full))
    return 0


def report_provider():
    """The report module of the validation package that ships with this mdrflash: the first
    of :data:`REPORT_PROVIDERS` whose folder sits beside this package's folder (the
    repository root of a checkout, site-packages for an installation) and holds the
    validation files. A package of the same name elsewhere on ``sys.path`` (e.g. another work
    tree's) is not used."""
    here = Path(__file__).resolve().parent.parent
    for name in REPORT_PROVIDERS:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        if spec is None or not spec.submodule_search_locations:
            continue
        folder = Path(list(spec.submodule_search_locations)[0]).resolve()
        if folder.parent == here and all((folder / f).is_file() for f in _PROVIDER_FILES):
            return importlib.import_module(f"{name}.report")
    raise ParameterError("mdrflash report needs the validation scripts, which are not "
                         f"installed beside {here / 'mdrflash'}: install from a checkout "
                         "(pip install -e .) or run python -m validation.report there")


def _cmd_report(args, argv):
    return report_provider().run_cli(argv, prog="mdrflash report")


def build_parser():
    p = Parser(prog="mdrflash", description="Flash temperatures of a Kelvin MDR chain "
               "sliding over a self-affine rough profile (Heise 2015).")
    from .provenance import package_version
    p.add_argument("--version", action="version", version=f"mdrflash {package_version()}")
    sub = p.add_subparsers(dest="command", parser_class=Parser)

    s = sub.add_parser("surface", help="generate a self-affine profile, or the profile of a "
                       "measured surface (--from-topography)")
    s.add_argument("--n", type=int, help="number of sites (>= 2)")
    s.add_argument("--dx", type=float, help="site spacing [m]")
    s.add_argument("--rms-height", type=float, help="RMS height h [m]")
    s.add_argument("--hurst", type=float, help="Hurst exponent in [-1, 3]")
    s.add_argument("--seed", type=int, default=None, help="random seed (reproducible)")
    s.add_argument("--out", required=True, help="output .npy (or text) file")
    s.add_argument("--from-topography", metavar="FILE", help="measured surface: a 2-D map gives "
                   "its 1-D MDR substitute (--n, --dx, --seed), a line scan is resampled to --dx")
    s.add_argument("--realisation", type=int, default=0, help="realisation index of the "
                   "substitute (phases from seed and realisation; default 0)")
    s.add_argument("--window", choices=("auto", "hann", "none"), default="auto",
                   help="window of the map's spectrum (auto: Hann unless --periodic)")
    _measured_options(s, "file")
    s.set_defaults(func=_cmd_surface)

    s = sub.add_parser("slide", help="steady sliding of the Kelvin chain over a profile")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--profile", help=".npy (1-D/2-D) or text file of heights [m]")
    g.add_argument("--topography", metavar="FILE", help="measured line scan (any format "
                   "SurfaceTopography reads, or plain text/CSV/.npy): units from the file, "
                   "detrended, closed by its end-to-end tilt, resampled to --dx if given")
    s.add_argument("--dx", type=float, help="site spacing [m] (required with --profile)")
    s.add_argument("--line", type=int, help="with --topography of a 2-D map: use the line "
                   "heights[:, LINE] along x")
    _measured_options(s, "file")
    s.add_argument("--shear-modulus", type=float, required=True, help="G [Pa]")
    s.add_argument("--viscosity", type=float, required=True, help="eta0 [Pa s] at T0")
    s.add_argument("--poisson", type=float, default=0.5, help="Poisson ratio (default 0.5)")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--velocity", type=float, help="sliding velocity v0 [m/s]")
    g.add_argument("--vbar", type=float, help="v0 tau0/dx")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--normal-force", type=float, help="normal force F_N [N]")
    g.add_argument("--Fbar", type=float, help="F_N/(k h)")
    g.add_argument("--indentation", type=float, help="rigid shift z0 [m] (displacement control)")
    s.add_argument("--isothermal", action="store_true", help="viscosity fixed at eta0 (with a "
                   "conductivity, temperatures are still evaluated from the powers)")
    s.add_argument("--lambda-star", type=float, help="effective conductivity lambda* [W/(m K)]")
    s.add_argument("--lambda-elastomer", type=float, help="elastomer conductivity [W/(m K)]")
    s.add_argument("--lambda-rigid", type=float, help="counter-body conductivity [W/(m K)] "
                   "(default inf with --lambda-elastomer)")
    s.add_argument("--T0", type=float, default=DEFAULT_T0,
                   help=f"reference temperature [K] (default {DEFAULT_T0:g})")
    s.add_argument("--activation", type=float, default=DEFAULT_ACTIVATION,
                   help=f"U0/(k_B T0) (default {DEFAULT_ACTIVATION:g})")
    s.add_argument("--power", choices=("paper", "dissipated"), default="paper",
                   help="site power model (default paper, Eqs. 43-44)")
    s.add_argument("--elastic-term", choices=("trapezoid", "paper"), default="trapezoid",
                   help="elastic force term (w_i + w_i+1)/2 (default) or w_i (paper scheme)")
    s.add_argument("--scheme", choices=("paper", "continuum"), default="paper",
                   help="discretisation: paper (default, contact decided at the sites) or "
                        "continuum (exact between the sites: no force jumps)")
    s.add_argument("--conductance", choices=("winkler", "peclet"), default="winkler",
                   help="heat removal of the sites: winkler (default, 2 lambda* dx) or peclet "
                        "(contacts conduct more as the elastomer streams past; needs "
                        "--diffusivity)")
    s.add_argument("--diffusivity", type=float, help="elastomer thermal diffusivity kappa "
                   "[m^2/s] (Pe = v0 a/(2 kappa) of a contact of half-width a)")
    s.add_argument("--partition", choices=("series", "parallel"), default=None,
                   help="two bodies: series (default, Eq. 37) or parallel (heat generated at "
                        "the interface; needs --lambda-elastomer)")
    s.add_argument("--wlf", nargs=3, type=float, metavar=("C1", "C2", "TREF"),
                   help="WLF viscosity law log10 a_T = -C1 (T - TREF)/(C2 + T - TREF), C2 and "
                        "TREF in K (instead of the activation law)")
    s.add_argument("--save", metavar="STATE.npz", help="write the state (site arrays, inputs, "
                   "material, provenance) for mdrflash.load_state / fem-reference state")
    s.add_argument("--json", action="store_true", help="print one JSON object (list for 2-D)")
    s.add_argument("--sites", action="store_true",
                   help="with --json and --scheme continuum: also the per-segment arrays (mean, "
                        "contact-part and free-part temperatures [K], contact heat [W], contact "
                        "measure and grazing length [m], free jumps) under 'segments'")
    s.set_defaults(func=_cmd_slide)

    s = sub.add_parser("demo", help="slide over one profile at a few (vbar, Fbar) and print a table")
    s.add_argument("--full", action="store_true", help="more realisations")
    s.set_defaults(func=_cmd_demo)

    from .sweep_cli import register
    register(sub)

    s = sub.add_parser("report", add_help=False,
                       help="run the validation scripts and write the validation report "
                            "(mdrflash report --help: its options)")
    s.set_defaults(func=_cmd_report, takes_rest=True)
    return p


def main(argv=None):
    """Entry point of the ``mdrflash`` console script; returns the exit code."""
    from .memory import retain_freed_memory
    retain_freed_memory()  # batches reuse their freed site arrays (no number changes)
    try:
        parser = build_parser()
        args, rest = parser.parse_known_args(argv)
        if not getattr(args, "func", None):
            if rest:
                parser.error(f"unrecognized arguments: {' '.join(rest)}")
            parser.print_help()
            return 2
        if getattr(args, "takes_rest", False):
            return args.func(args, rest)
        if rest:
            parser.error(f"unrecognized arguments: {' '.join(rest)}")
        return args.func(args)
    except ParameterError as exc:
        print(f"mdrflash: error: {exc}", file=sys.stderr)
        return 2
    except ConvergenceError as exc:
        print(f"mdrflash: not converged: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("mdrflash: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
