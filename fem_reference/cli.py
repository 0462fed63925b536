"""``fem-reference``: command line of the half-space heat reference.

The CLI solves the scaled problem (``a = lambda = 1``, ``Delta T = 1`` or
``q = 1``), so every number it prints is dimensionless: heat flows in units of
``a lambda Delta T``, temperatures of the flux problem in units of
``q a / lambda``. ``Pe = v0 a / (2 kappa)``.

Subcommands::

    fem-reference disk --bc isothermal --peclet PE [--refine K] [--json] [--vtu PATH] [--png PATH]
    fem-reference disk --bc flux --peclet PE ...
    fem-reference disk --bc profile --peclet PE ...        # T(r) = 1 - r^2/a^2
    fem-reference two-body --lambda1 L1 --lambda2 L2 [--refine K] [--json] [--vtu PATH] [--png PATH]
    fem-reference crosscheck [--refine K] [--no-locate] [--json] [--png PATH]
    fem-reference state STATE.npz --diffusivity KAPPA [--contacts hottest:N|all] [--vtu DIR] [--json]
                  [--refine K] [--base-cells N]
    fem-reference conductance-table [--base-cells N] [--json]

``state`` runs the FEM on the contacts of a saved chain state (:doc:`/model/heat-3d`, physical
units: temperatures in K): see :func:`fem_reference.chain.state_crosscheck`.

Exit codes: 0 success, 1 solver failure (one line on stderr), 2 bad input or any other
error (one line on stderr naming it, never a traceback), 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import time

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """Argument parser whose errors are a single line on stderr and exit code 2."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def _nonneg_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    """The ``fem-reference`` argument parser."""
    p = _Parser(prog="fem-reference", description="3D finite-element reference for the MDR flash-temperature model.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(sp):
        sp.add_argument("--refine", type=_nonneg_int, default=0, help="refinement level K (cells x sqrt(2) per level)")
        sp.add_argument("--json", action="store_true", help="print one JSON object")
        sp.add_argument("--vtu", metavar="PATH", help="write temperature and heat flux to a .vtu file")
        sp.add_argument("--png", metavar="PATH", help="write an off-screen rendering of the surface temperature")

    d = sub.add_parser("disk", help="disk on a half-space, T -> 0 far away")
    d.add_argument("--bc", choices=("isothermal", "flux", "profile"), default="isothermal")
    d.add_argument("--peclet", type=_float, default=0.0, help="Pe = v0 a / (2 kappa), default 0")
    d.add_argument("--outer-radius", type=_float, default=None, help="outer radius in units of a")
    d.add_argument("--method", choices=("auto", "axisymmetric", "3d"), default="auto")
    common(d)

    t = sub.add_parser("two-body", help="two half-spaces in series through the disk, Pe = 0")
    t.add_argument("--lambda1", type=_float, required=True, help="conductivity of body 1 (z < 0)")
    t.add_argument("--lambda2", type=_float, required=True, help="conductivity of body 2 (z > 0)")
    t.add_argument("--outer-radius", type=_float, default=None, help="outer radius in units of a")
    common(t)

    c = sub.add_parser("crosscheck", help="Winkler conductance over Pe (isothermal disk, 3D)")
    c.add_argument("--refine", type=_nonneg_int, default=0)
    c.add_argument("--peclets", type=_float, nargs="+", default=None, help="Peclet numbers (default 0 0.01 0.1 0.5 1 2 5 10)")
    c.add_argument("--no-locate", action="store_true", help="interpolate the 1%%/5%% limits instead of root finding")
    c.add_argument("--json", action="store_true")
    c.add_argument("--png", metavar="PATH", help="plot of the table")

    s = sub.add_parser("state", help="FEM on the contacts of a saved chain state (mdrflash slide --save)")
    s.add_argument("state", metavar="STATE", help="state file (.npz)")
    s.add_argument("--diffusivity", type=_float, required=True, help="elastomer thermal diffusivity kappa [m^2/s]")
    s.add_argument("--contacts", default="hottest:3", help="'hottest:N' (default hottest:3) or 'all'")
    s.add_argument("--refine", type=_nonneg_int, default=0, help="refinement level K of the FEM meshes")
    s.add_argument("--base-cells", type=_nonneg_int, default=None,
                   help="cells per quarter turn of the FEM meshes at K = 0 (default: the default meshes)")
    s.add_argument("--vtu", metavar="DIR", help="write each contact's field to DIR/contact_<k>.vtu")
    s.add_argument("--json", action="store_true", help="print one JSON object")

    t2 = sub.add_parser("conductance-table", help="g_iso(Pe) of the moving isothermal disk (Richardson-extrapolated)")
    t2.add_argument("--base-cells", type=_nonneg_int, default=12, help="cells per quarter turn of the coarsest mesh")
    t2.add_argument("--json", action="store_true")
    return p


def _fail(code: int, message: str) -> int:
    lines = [ln.strip() for ln in str(message).splitlines() if ln.strip()]
    sys.stderr.write(f"fem-reference: error: {' '.join(lines) if lines else 'failed'}\n")
    return code


def _run(args) -> dict:
    from fem_reference import export, solve
    from fem_reference.provenance import provenance

    start = time.perf_counter()
    if args.command == "state":
        from fem_reference.chain import load_state, parse_contacts, state_crosscheck

        parse_contacts(args.contacts)  # bad --contacts fails before any work
        if not (args.diffusivity > 0 and args.diffusivity < float("inf")):
            raise ValueError(f"diffusivity must be a finite number > 0 [m^2/s], got {args.diffusivity!r}")
        try:
            state = load_state(args.state)  # mdrflash.load_state: ParameterError (a ValueError) -> exit 2
        except (OSError, KeyError) as exc:
            raise ValueError(f"cannot read state file {args.state!r}: {exc}") from None
        mesh = {"refine": args.refine}
        if args.base_cells:  # 0 or absent: the default meshes
            mesh["base_cells"] = args.base_cells
        out = state_crosscheck(state, args.diffusivity, contacts=args.contacts, vtu_dir=args.vtu, **mesh)
        for name, rec in out["chains"].items():
            if not rec["usable"]:
                why = rec.get("error") or rec.get("status_message")
                sys.stderr.write(f"fem-reference: warning: the {name} chain reports no temperatures: {why}\n")
        return out
    if args.command == "conductance-table":
        from fem_reference.crosscheck import conductance_table

        return conductance_table(base_cells=args.base_cells or None)
    if args.command == "crosscheck":
        from fem_reference.crosscheck import DEFAULT_PECLETS, winkler_crosscheck

        table = winkler_crosscheck(
            peclets=tuple(args.peclets) if args.peclets else DEFAULT_PECLETS,
            refine=args.refine,
            locate=not args.no_locate,
        )
        if args.png:
            export.plot_crosscheck(table, args.png)
        out = table.as_dict()
        out["seconds"] = time.perf_counter() - start
        return out
    if args.command == "disk":
        params = {"bc": args.bc, "peclet": args.peclet, "refine": args.refine, "outer_radius": args.outer_radius, "method": args.method}
        result = solve.disk(args.bc, peclet=args.peclet, refine=args.refine, outer_radius=args.outer_radius, method=args.method)
    else:
        params = {"lambda1": args.lambda1, "lambda2": args.lambda2, "refine": args.refine, "outer_radius": args.outer_radius}
        result = solve.two_body(args.lambda1, args.lambda2, refine=args.refine, outer_radius=args.outer_radius)
    files = {}
    if args.vtu:
        files["vtu"] = str(export.write_vtu(result, args.vtu))
    if args.png:
        files["png"] = str(export.surface_png(result, args.png))
    out = result.as_dict()
    solve_seconds = out.pop("seconds")
    out.update(provenance(params))
    out["timings"] = {**out.get("timings", {}), "solve_total": solve_seconds}
    out["seconds"] = solve_seconds
    out["wall_seconds"] = time.perf_counter() - start
    out["files"] = files
    return out


def _print_human(out: dict) -> None:
    if "contacts" in out:
        print(f"heat outside contacts: {out['heat_outside_contacts_fraction']:.4g} of {out['total_heat']:.4g} W")
        for name, rec in out["chains"].items():
            print(f"{name} chain: {rec['source']}, {rec.get('status_message', rec.get('error', rec.get('status')))}")
        print(f"{'centre um':>10} {'a um':>7} {'Pe':>8} {'Q W':>10} {'FEM mean/max K':>20} {'Winkler mean/max K':>20} "
              f"{'Peclet mean/max K':>20} {'g':>6} {'match':>8}")

        def pair(d):
            return "-" if d is None or d.get("mean_dT") is None else f"{d['mean_dT']:.4g}/{d['max_dT']:.4g}"

        for c in out["contacts"]:
            p = c["peclet_aware"]
            g = f"{p['factor']:.3g}" if p.get("factor") is not None else "-"
            print(f"{c['centre'] * 1e6:10.2f} {c['half_width'] * 1e6:7.2f} {c['peclet']:8.3g} {c['heat_flow']:10.3e} "
                  f"{pair(c['fem_corrected'] or c['fem']):>20} {pair(c['winkler']):>20} {pair(p):>20} {g:>6} "
                  f"{p.get('match', 'failed'):>8}")
        return
    if "rows" in out and "pe0" in out:
        for r in out["rows"]:
            print(f"{r['peclet']:8.3g} {r['extrapolated']:.7g} (order {r['order']:.2f}, {r['order_used']})")
        return
    if "rows" in out:
        print(f"{'Pe':>8} {'Q/(4a lam dT)':>14} {'corrected':>10} {'1+2Pe/pi':>9} {'dofs':>7} {'s':>6}")
        for r in out["rows"]:
            print(
                f"{r['peclet']:8.3g} {r['conductance_ratio']:14.5f} {r['conductance_ratio_corrected']:10.5f} "
                f"{r['small_peclet_asymptote']:9.5f} {r['dofs']:7d} {r['seconds']:6.1f}"
            )
        for k, v in out["limits"].items():
            print(f"Winkler conductance within {k} up to Pe = {v:.4g}" if v else f"{k}: not bracketed")
        return
    keys = [
        "bc", "peclet", "method", "conductance_ratio", "heat_flow", "mean_temperature", "max_temperature",
        "interface_temperature", "dofs", "seconds",
    ]
    for k in keys:
        if k in out:
            v = out[k]
            print(f"{k:>22}: {v:.6g}" if isinstance(v, float) else f"{k:>22}: {v}")
    for k, v in out.get("files", {}).items():
        print(f"{k:>22}: {v}")


def main(argv=None) -> int:
    """Entry point of ``fem-reference``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from fem_reference.solve import SolverError

    try:
        out = _run(args)
        if args.json:
            text = json.dumps(out, default=float)
        else:  # formatted in full first: an error leaves no half-printed table
            buf = io.StringIO()
            with contextlib.redirect_stdout(buf):
                _print_human(out)
            text = buf.getvalue()
    except ValueError as exc:  # bad input (mdrflash.ParameterError is one)
        return _fail(2, str(exc))
    except SolverError as exc:
        return _fail(1, str(exc))
    except KeyboardInterrupt:
        return _fail(130, "interrupted")
    except OSError as exc:  # e.g. a --vtu/--png path that cannot be written
        return _fail(2, f"{exc.strerror or exc}{f': {exc.filename}' if exc.filename else ''}")
    except Exception as exc:  # noqa: BLE001 - never a traceback: one line naming the error
        return _fail(2, f"internal error ({type(exc).__name__}): {exc}")
    sys.stdout.write(text + "\n" if args.json else text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
