"""The validation report: run every validation script and write a self-contained report.

``mdrflash report`` dispatches here (``python -m validation.report`` does the same from a
checkout). :func:`build_report` runs the scripts listed in :data:`SCRIPTS` (each
``run(quick) -> dict``, see ``__init__.py`` for the contract), then writes into the output
directory

* ``index.html`` — self-contained (figures embedded as base64 PNG); the first screen holds
  the title, a provenance line and the headline verdicts with their numbers;
* ``report.md`` — the same content, figures referenced as files;
* ``figures/*.png`` — every figure, with provenance in the PNG metadata;
* ``data/*.nc`` (NetCDF, provenance in the attributes) and ``data/*.csv`` (provenance in
  ``#`` header lines): the numbers behind every figure and table; ``data/checks.csv`` and
  ``data/checks.json`` hold every check and finding at full precision (the report's numbers
  are these, formatted);
* ``data/sweeps/*.nc`` — the raw sweeps (every realisation; checkpointed while running, and
  reused by a later run with the same configuration);
* ``vtu/*.vtu`` — representative 1D chain states (line meshes) and FEM fields for ParaView;
* ``provenance.json``.

Conventions: a *check* states a property with a tolerance and passes or fails; a *finding*
is an informative number (no verdict). Non-converged solves are never dropped silently:
every script counts them per point.

Rendering: the report is a list of typed blocks (:class:`Heading`, :class:`Paragraph`,
:class:`BulletList`, :class:`Table`, :class:`Figure`, :class:`CodeBlock`; checks and findings
as :class:`CheckRow`). They are written once, as CommonMark (``report.md``), and the HTML is
that Markdown rendered by markdown-it-py. Why markdown-it-py rather than a template engine:
``report.md`` is one of the two outputs anyway, so rendering the HTML *from* it means the two
cannot disagree, and the report's text (links, code spans in prose) is Markdown already; a
CommonMark parser escapes everything correctly, and its token stream takes the three things
the HTML needs beyond plain Markdown as small rules: heading ids (the same slugs the Markdown
links use), the PASS/FAIL/INFO cell colours, and figures embedded as base64. Text that comes
from the scripts is plain text and is escaped (:func:`escape`); the report's own markup is
marked :class:`Md`.
"""

import base64
import csv
import dataclasses
import html
import importlib
import json
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mdrflash import io
from mdrflash.errors import ParameterError
from mdrflash.provenance import provenance
from mdrflash.status import USABLE_FORCE_RTOL, Status

from . import SCRIPTS
from . import _common as C

#: headline verdicts in first-screen order: (script, check or finding name)
HEADLINE = (
    ("check_continuum", "energy_balance"),
    ("check_continuum", "no_excluded_solve"),
    ("check_continuum", "beyond_excluded"),
    ("check_discretisation", "vbar_within5_mu_thermal"),
    ("check_coupling", "beta_T_rough_max"),
    ("fig5_mean_temperature", "isothermal_eq55"),
    ("fig5_mean_temperature", "v2_slope"),
    ("check_full_contact", "thermal_eq56_paper"),
    ("check_fem_winkler", "pe_1pct"),
    ("check_fem_winkler", "pe_5pct"),
    ("check_fem_winkler", "vbar_max_single_site"),
    ("check_fem_state", "peclet_mean"),
    ("check_thermal_friction", "mu_drop_headline"),
    ("check_thermal_friction", "mu_drop_headline_continuum"),
    ("check_collapse", "collapse"),
    ("check_power_models", "residual_paper_mean"),
    ("check_power_models", "residual_dissipated_mean"),
    ("fig8_exponents", "max_diff_all"),
    ("fig6_flash_map", "flash_max_reliable"),
    ("fig6_flash_map", "flash_max_reliable_continuum"),
    ("fig5_mean_temperature", "partial_slope_range"),
)

SCHEME_NOTE = (
    "Every number is tagged with the discretisation it comes from: [paper] is the paper's site "
    "scheme (:doc:`/model/chain`: contact decided at the sites; the reproduction), [continuum] the "
    "continuum-consistent scheme (:doc:`/model/continuum`: the same chain solved exactly between the sites "
    "on the piecewise-linear profile; identical to [paper] in full contact). Figures show both, "
    "side by side (maps) or overlaid (curves); tables carry a scheme column.")

KNOWN_BEHAVIOUR = (
    "[paper] scheme only — force jumps (:doc:`/model/chain`): a site behind a contact starts touching with a finite force, so "
    "a force-controlled target can fall inside a jump, mostly at small v̄ (≤ 0.1) and small F̄ "
    "(≤ 0.5), in up to ~10 % of the realisations there. The solver returns the jump's state "
    "flagged (converged = False, status force_jump) with its force residual (below ~1 % here). "
    "Such states are kept in the means and counted per point.",
    "[paper] scheme only — thermal force jumps (thermal solve): at a grazing site the contact status can flip with "
    "the site's own temperature, so between two self-consistent states there is a window of "
    "indentations without one. With the paper power model an unloading site in contact is "
    "cooled by the reversible elastic power while the same site free is heated, which makes "
    "such windows common. The solver returns the nearest self-consistent state, flagged "
    "(status thermal_force_jump) with its force residual. At weak heating the residual is "
    "small; at strong heating (v̄ = 10, F̄ ≥ 5 at λ* = 1e-6, ΔT_flash/T0 ≳ 0.05) and in "
    "partial contact at the high force of Fig. 5 it is often tens of % or more: the state "
    f"belongs to a different force. The report keeps a flagged state only within "
    f"{100 * USABLE_FORCE_RTOL:g} % of the target force and excludes the rest; excluded "
    "solves (together with any solve without a state at all) are counted at every point. "
    "Where many are excluded the mean of the rest is biased (the hottest realisations are "
    "excluded most). The dissipated power model (every p ≥ 0) has far fewer such windows.",
    "[continuum] scheme: no force jumps and no thermal force jumps (every target force is met); "
    "its solves fail only at extreme heating, where the force iteration hits its limit "
    "(status iteration_limit): Fig. 5 at v̄ ≥ 100 for H ≤ 0 (ΔT/T0 of 10-100) and the "
    "strongest coupling of the Λ study; counted and reproduced in the continuum section.",
    "Discretisation: at small v̄ the [paper] scheme's friction and contacts are a site "
    "artefact (the continuum scheme is their dx → 0 limit, see the Discretisation section); "
    "temperatures are per site in both schemes, so flash temperatures of contacts narrower than "
    "a site depend on dx in both.",
    "Eq. 58 (the paper's exponent fits) was read from a garbled text and its fit ranges are "
    "not stated: differences from it are reported, not judged.",
)

VERDICTS = ("PASS", "FAIL", "INFO")


# ---------------------------------------------------------------------------------------------
# typed blocks and their Markdown
# ---------------------------------------------------------------------------------------------

class Md(str):
    """Markdown source (written as is); plain ``str`` is text and is escaped."""


_ESCAPE = re.compile(r"([\\`*\[\]<>|])|(?<![0-9A-Za-z])_|_(?![0-9A-Za-z])")


def escape(text):
    """Plain text as CommonMark inline text: backslash-escape what could start markup
    (``\\ ` * [ ] < > |``, and ``_`` at a word boundary; ``p_i`` stays as is)."""
    return _ESCAPE.sub(lambda m: "\\" + m.group(0), str(text)).replace("\n", " ")


def md(*parts):
    """Concatenate ``parts`` into :class:`Md`, escaping the plain ones."""
    return Md("".join(p if isinstance(p, Md) else escape(p) for p in parts))


def link(text, target):
    """A Markdown link (``target``: a relative path or ``#anchor``)."""
    return Md(f"[{escape(text)}]({target})")


def code(text):
    """An inline code span."""
    return Md(f"`{text}`")


def slug(text):
    """The heading id (GitHub's rule: lower case, punctuation dropped, spaces to hyphens)."""
    return re.sub(r"[^\w\- ]", "", str(text).strip().lower()).replace(" ", "-")


@dataclass(frozen=True)
class Heading:
    text: str
    level: int = 2

    def markdown(self):
        return f"{'#' * self.level} {escape(self.text)}"


@dataclass(frozen=True)
class Paragraph:
    text: str
    emphasis: bool = False

    def markdown(self):
        body = md(self.text)
        return f"*{body}*" if self.emphasis else body


@dataclass(frozen=True)
class BulletList:
    items: tuple

    def markdown(self):
        return "\n".join(f"- {md(item)}" for item in self.items)


@dataclass(frozen=True)
class Table:
    columns: tuple
    rows: tuple

    def markdown(self):
        def line(cells):
            return "| " + " | ".join(md(c) for c in cells) + " |"
        return "\n".join([line(self.columns), "|" + "|".join("---" for _ in self.columns) + "|"]
                         + [line(r) for r in self.rows])


@dataclass(frozen=True)
class Figure:
    path: str      # relative to the report directory
    caption: str

    def markdown(self):
        return (f"![{escape(self.caption)}]({self.path})\n\n"
                f"*{escape(self.caption)}* ({link(self.path, self.path)})")


@dataclass(frozen=True)
class CodeBlock:
    text: str
    language: str = "json"

    def markdown(self):
        return f"```{self.language}\n{self.text}\n```"


@dataclass(frozen=True)
class CheckRow:
    """One check or finding of a script, as the report shows it."""

    script: str
    kind: str              # "check" or "finding"
    name: str
    label: str
    value: float
    digits: int = 4
    detail: str = ""
    tolerance: float | None = None
    criterion: str = ""
    passed: bool | None = None
    unit: str = ""
    headline: bool = False
    source: str = ""

    @classmethod
    def of(cls, row):
        """From a row of ``checks.json`` (a check or finding dict with script and kind)."""
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in row.items() if k in names})

    @property
    def ref(self):
        return f"{self.script}/{self.name}"

    @property
    def verdict(self):
        if self.kind == "finding":
            return "INFO"
        return "PASS" if self.passed else "FAIL"

    @property
    def shown_value(self):
        return C.fmt(self.value, self.digits)

    @property
    def tolerance_text(self):
        if self.kind == "finding":
            return self.unit or ""
        return f"{self.criterion} (tol {C.fmt(self.tolerance, 3)})"


def to_markdown(blocks):
    """The blocks as one CommonMark document."""
    return "\n\n".join(b.markdown() for b in blocks) + "\n"


# ---------------------------------------------------------------------------------------------
# HTML: the Markdown through markdown-it-py
# ---------------------------------------------------------------------------------------------

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1200px;
margin:1.5em auto;padding:0 1em;color:#1d1d1f;line-height:1.45}
h1{font-size:1.7em;margin-bottom:.2em}h2{margin-top:1.8em;border-bottom:1px solid #ddd}
h1+p{color:#555;font-size:.88em;margin-bottom:1em}
table{border-collapse:collapse;margin:.6em 0;font-size:.86em}
td,th{border:1px solid #ccc;padding:.25em .5em;vertical-align:top}
th{background:#f3f3f3}
td.PASS{background:#d9f2d9;font-weight:600}td.FAIL{background:#f7d4d4;font-weight:600}
td.INFO{background:#e6eefb}
#headline-verdicts+table td:nth-child(2){font-family:ui-monospace,monospace;white-space:nowrap}
#headline-verdicts+table td:nth-child(5){font-size:.9em;color:#333;max-width:30em}
img{max-width:100%;border:1px solid #eee}
pre{background:#f7f7f7;padding:.8em;overflow-x:auto;font-size:.8em}
code{background:#f3f3f3;padding:0 .2em}
"""

_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style></head><body>
{body}</body></html>
"""


def _report_rules(state):
    """Core rule: heading ids (:func:`slug`, numbered when repeated, as GitHub does) and
    the verdict class of PASS/FAIL/INFO table cells."""
    seen = {}
    tokens = state.tokens
    for i, tok in enumerate(tokens[:-1]):
        nxt = tokens[i + 1]
        if tok.type == "heading_open":
            base = slug(nxt.content)
            n = seen.get(base, 0)
            seen[base] = n + 1
            tok.attrSet("id", base if n == 0 else f"{base}-{n}")
        elif tok.type == "td_open" and nxt.type == "inline" and nxt.content in VERDICTS:
            tok.attrSet("class", nxt.content)


def _embedded_image(self, tokens, idx, options, env):
    """Render rule: an image's ``src`` (a file below ``env["root"]``) as a base64 data URI."""
    tok = tokens[idx]
    data = (Path(env["root"]) / tok.attrGet("src")).read_bytes()
    tok.attrSet("src", "data:image/png;base64," + base64.b64encode(data).decode("ascii"))
    return self.image(tokens, idx, options, env)


def to_html(markdown, root, title):
    """A self-contained HTML page of ``markdown``; images are read from ``root``."""
    from markdown_it import MarkdownIt
    parser = MarkdownIt("commonmark", {"html": False}).enable("table")
    parser.core.ruler.push("report_attributes", _report_rules)
    parser.add_render_rule("image", _embedded_image)
    body = parser.render(markdown, {"root": str(root)})
    return _PAGE.format(title=html.escape(title), css=_CSS, body=body)


# ---------------------------------------------------------------------------------------------
# writers
# ---------------------------------------------------------------------------------------------

def write_netcdf(ds, path, prov):
    """Write a script's Dataset with provenance attributes (booleans stored as int8)."""
    ds = ds.copy()
    for v in list(ds.data_vars) + list(ds.coords):
        if ds[v].dtype == bool:
            ds[v] = ds[v].astype(np.int8)
    return io.write_netcdf(path, ds, attrs={"provenance": io.dumps(prov)})


def write_csv(tab, path, prov, title=""):
    """Write a table dict (``caption, columns, rows``) with provenance header lines."""
    def writer(fh):
        fh.write(f"# {title or tab.get('caption', '')}\n")
        if title and tab.get("caption"):
            fh.write(f"# {tab['caption']}\n")
        for key in ("package", "version", "git_commit", "command", "created", "host"):
            fh.write(f"# {key}: {prov.get(key)}\n")
        fh.write(f"# versions: {io.dumps(prov.get('versions', {}))}\n")
        fh.write(f"# parameters: {io.dumps(prov.get('parameters', {}))}\n")
        w = csv.writer(fh)
        w.writerow(tab["columns"])
        for row in tab["rows"]:
            w.writerow([_csv_value(v) for v in row])
    io.atomic_write(path, writer, binary=False)
    return Path(path)


def _csv_value(v):
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (np.integer,)):
        return int(v)
    return v


def read_csv(path):
    """Read a CSV written by :func:`write_csv`: (header comment lines, columns, rows)."""
    comments, lines = [], []
    with open(path, newline="") as fh:
        for line in fh:
            (comments if line.startswith("#") else lines).append(line)
    rows = list(csv.reader(lines))
    return comments, rows[0], rows[1:]


def write_chain_vtu(state, path, prov):
    """A 1D chain state as a ``.vtu`` line mesh (meshio): points ``(x_i, 0, z_i)``, point
    data ``w, f, p, T, contact, z, indentation`` (SI); a ``.json`` sidecar holds the
    provenance and the state's parameters."""
    import meshio
    x = np.asarray(state["x"], float)
    z = np.asarray(state["z"], float)
    pts = np.column_stack([x, np.zeros_like(x), z])
    n = len(x)
    cells = [("line", np.column_stack([np.arange(n - 1), np.arange(1, n)]))]
    pdata = {k: np.nan_to_num(np.asarray(state[k], float), nan=0.0)
             for k in ("w", "f", "p", "T", "indentation", "z")}
    pdata["contact"] = np.asarray(state["contact"], np.int32)
    path = Path(path)
    mesh = meshio.Mesh(pts, cells, point_data=pdata)
    io.atomic_replace(path, lambda tmp: meshio.write(tmp, mesh, file_format="vtu"))
    io.write_json(path.with_name(path.name + ".json"),
                  {**prov, "state": state.get("parameters", {}),
                   "point_data_units": {"w": "m", "f": "N", "p": "W", "T": "K",
                                        "indentation": "m (z + z0)", "z": "m", "contact": "1"},
                   "note": "warp by 'w' (negative z) to see the elastomer surface"})
    return path


# ---------------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------------

def build_report(out, *, quick=True, workers=None, only=None, log=None):
    """Run the validation scripts and write the report into ``out``.

    Parameters
    ----------
    out : str or Path
        Output directory (created; an existing one is reused, its sweeps resumed).
    quick : bool
        Fewer realisations and grid points, same code path (one process; about
        3.5 min once the numba kernels are compiled, a first run compiles them too: ~8 min).
    workers : int, optional
        Process-pool size of the sweeps (default: serial for quick, ``os.cpu_count()`` for
        full).
    only : list of str, optional
        Run only these scripts (the report then covers them only).
    log : callable, optional
        Progress messages (default: stderr).

    Returns
    -------
    dict
        ``index, markdown, checks_passed, checks_failed, wall_s, results`` (the scripts'
        result dicts).
    """
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    t_start = time.perf_counter()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out {out}: exists and is not a directory")
    names = list(SCRIPTS) if not only else list(only)
    for n in names:
        if n not in SCRIPTS:
            raise ParameterError(f"--only {n}: unknown script; scripts are {', '.join(SCRIPTS)}")
    try:
        for sub in ("figures", "data/sweeps", "vtu"):
            (out / sub).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"--out {out}: cannot create the directory: {exc}") from None
    if workers is None:
        workers = None if quick else (os.cpu_count() or 1)
    results, sections = {}, []
    for name in names:
        mod = importlib.import_module(f".{name}", __package__)
        t0 = time.perf_counter()
        log(f"mdrflash report: {name} ({'quick' if quick else 'full'}) ...")
        res = mod.run(quick=quick, workdir=out / "data" / "sweeps", workers=workers)
        t_run = time.perf_counter() - t0
        prov = C.provenance_of(res)
        files = {"data": [], "figures": [], "vtu": []}
        for key, ds in res.get("data", {}).items():
            files["data"].append(write_netcdf(ds, out / "data" / f"{name}_{key}.nc", prov))
        for key, tab in res.get("tables", {}).items():
            files["data"].append(write_csv(tab, out / "data" / f"{name}_{key}.csv", prov,
                                           title=f"{res['title']}: {key}"))
        for key, st in res.get("states", {}).items():
            files["vtu"].append(write_chain_vtu(st, out / "vtu" / f"{name}_{key}.vtu", prov))
        if res.get("fields"):
            from fem_reference.export import write_vtu
            for key, field in res["fields"].items():
                files["vtu"].append(write_vtu(field, out / "vtu" / f"{name}_{key}.vtu"))
        t1 = time.perf_counter()
        figs = mod.plot(res, out / "figures")
        res["timings"]["plot_s"] = time.perf_counter() - t1
        res["timings"]["total_s"] = time.perf_counter() - t0
        files["figures"] = figs
        results[name] = res
        sections.append((name, res, files))
        npass = sum(c["passed"] for c in res["checks"])
        log(f"mdrflash report: {name}: {npass}/{len(res['checks'])} checks passed "
            f"({t_run:.1f} s run, {res['timings']['total_s']:.1f} s total)")
    failures = _failure_totals(out / "data" / "sweeps")
    wall = time.perf_counter() - t_start
    prov = provenance({"quick": quick, "workers": workers, "scripts": names},
                      {"wall_s": wall, **{n: r["timings"] for n, r in results.items()}})
    rows = []
    for name, res, _ in sections:
        for c in res["checks"]:
            rows.append({"script": name, "kind": "check", **c})
        for f in res["findings"]:
            rows.append({"script": name, "kind": "finding", **f})
    _write_checks(rows, out / "data", prov)
    io.write_json(out / "provenance.json", prov)
    blocks = report_blocks(sections, [CheckRow.of(r) for r in rows], prov, failures, quick,
                           wall, out)
    text = to_markdown(blocks)
    io.atomic_write(out / "report.md", lambda fh: fh.write(text), binary=False)
    page = to_html(text, out, blocks[0].text)
    io.atomic_write(out / "index.html", lambda fh: fh.write(page), binary=False)
    npass = sum(r["passed"] for r in rows if r["kind"] == "check")
    nfail = sum(not r["passed"] for r in rows if r["kind"] == "check")
    return {"index": out / "index.html", "markdown": out / "report.md", "checks_passed": npass,
            "checks_failed": nfail, "wall_s": wall, "results": results}


_COUNTS = ("solves", "failed", "off_target", "force_jump", "exceptions")


def _failure_totals(sweep_dir):
    """Totals over every raw sweep (and per scheme, ``by_scheme``): solves, failed,
    force-jump, solver exceptions."""
    from mdrflash.sweep import open_results
    tot = {**{k: 0 for k in _COUNTS}, "files": [], "compute_s": 0.0, "by_scheme": {}}
    for p in sorted(Path(sweep_dir).glob("*.nc")):
        ds = open_results(p)
        try:  # wall time of the run that computed the sweep (recorded in the file)
            tot["compute_s"] += float(json.loads(ds.attrs["provenance"])["timings"]["wall_s"])
        except (KeyError, TypeError, ValueError):
            tot["compute_s"] += float(ds.attrs.get("seconds", 0.0))
        n = {"solves": int(ds["converged"].size), "failed": int(C.failed(ds).sum()),
             "off_target": int(C.off_target(ds).sum()), "force_jump": int(C.jump(ds).sum()),
             "exceptions": int((ds["status"] == Status.EXCEPTION).sum())}
        per = tot["by_scheme"].setdefault(C.scheme_of(ds), {**{k: 0 for k in _COUNTS},
                                                            "files": 0})
        for k, v in n.items():
            tot[k] += v
            per[k] += v
        per["files"] += 1
        tot["files"].append(p.name)
    return tot


def _write_checks(rows, data_dir, prov):
    cols = ["script", "kind", "name", "label", "value", "tolerance", "criterion", "passed",
            "unit", "headline", "digits", "source", "detail"]
    tab = {"caption": "every check and finding of the report (values at full precision)",
           "columns": cols, "rows": [[r.get(c, "") for c in cols] for r in rows]}
    write_csv(tab, data_dir / "checks.csv", prov, title="mdrflash validation: checks and findings")
    io.write_json(data_dir / "checks.json", {"provenance": prov, "rows": rows})


def headline_rows(rows):
    """The headline rows in first-screen order (curated list first, then other flagged)."""
    by = {(r.script, r.name): r for r in rows}
    out = [by[k] for k in HEADLINE if k in by]
    out += [r for r in rows if r.headline and (r.script, r.name) not in HEADLINE]
    return out


def report_blocks(sections, rows, prov, failures, quick, wall, out):
    """The report as a list of typed blocks (rendered to Markdown, and from it to HTML)."""
    mode = "quick" if quick else "full"
    v = prov["versions"]
    B = [Heading(f"mdrflash validation report ({mode})", 1),
         Paragraph(md(f"mdrflash {prov['version']} · commit {prov['git_commit']} · "
                      f"{prov['created']} · ", code(prov["command"]), f" · wall time {wall:.1f} s "
                      f"· host {prov['host']} · Python {prov['python']}, numpy {v['numpy']}, "
                      f"scipy {v['scipy']}, numba {v['numba']}, scikit-fem {v['scikit-fem']}, "
                      f"xarray {v['xarray']} · {prov['platform']}"), emphasis=True)]
    checks = [r for r in rows if r.kind == "check"]
    failed = [r for r in checks if not r.passed]
    B.append(Paragraph(
        f"Heise (2015), 'Flash temperatures generated by friction of a viscoelastic body', "
        f"reproduced with the Kelvin MDR chain of the model pages (docs/model). {len(checks) - len(failed)} of "
        f"{len(checks)} checks pass"
        + (f"; FAILED: {', '.join(r.ref for r in failed)}" if failed else "") + "."))
    B.append(Paragraph(SCHEME_NOTE))
    B.append(Heading("Headline verdicts"))
    B.append(Table(("Check", "Value", "Criterion (tolerance) / unit", "Verdict", "Detail", "Ref"),
                   tuple((r.label, r.shown_value, r.tolerance_text, r.verdict, r.detail, r.ref)
                         for r in headline_rows(rows))))
    tol = f"{100 * USABLE_FORCE_RTOL:g} %"
    parts = []
    for scheme, t in sorted(failures["by_scheme"].items(),
                            key=lambda kv: (C.SCHEMES + (kv[0],)).index(kv[0])):
        fr = t["failed"] / t["solves"] if t["solves"] else float("nan")
        parts.append(
            f"[{scheme}] {t['solves']} solves in {t['files']} sweeps; excluded from the means "
            f"(counted and shown per point): {t['failed']} ({100 * fr:.2f} %), of which "
            f"{t['off_target']} flagged states more than {tol} off the target force and "
            f"{t['failed'] - t['off_target']} without a state; flagged jump states kept "
            f"(within {tol}): {t['force_jump']}"
            + (f"; solver exceptions (recorded as failed, see Limitations): {t['exceptions']}"
               if t["exceptions"] else ""))
    B.append(Paragraph(
        "Sweep solves per scheme: " + ". ".join(parts)
        + f". The {len(failures['files'])} sweeps took {failures['compute_s']:.0f} s to "
          "compute (as recorded in their files; a rerun reuses them). Scripts that solve "
          "directly (full-contact, collapse, discretisation checks) count their own."))
    limitations, prov_title = "Known behaviour and limitations", "Provenance"
    B.append(Heading("Contents"))
    B.append(BulletList(tuple(link(res["title"], f"#{slug(res['title'])}")
                              for _, res, _ in sections)
                        + (link(limitations, f"#{slug(limitations)}"),
                           link(prov_title, f"#{slug(prov_title)}"))))
    by_script = {}
    for r in rows:
        by_script.setdefault(r.script, []).append(r)
    for name, res, files in sections:
        mine = by_script.get(name, [])
        B.append(Heading(res["title"]))
        B.append(Paragraph(res["summary"]))
        own_checks = [r for r in mine if r.kind == "check"]
        findings = [r for r in mine if r.kind == "finding"]
        if own_checks:
            B.append(Heading("Checks", 3))
            B.append(Table(("Check", "Value", "Criterion", "Tolerance", "Verdict", "Detail"),
                           tuple((r.label, r.shown_value, r.criterion, C.fmt(r.tolerance, 3),
                                  r.verdict, r.detail) for r in own_checks)))
        if findings:
            B.append(Heading("Findings (informative)", 3))
            B.append(Table(("Finding", "Value", "Unit", "Detail"),
                           tuple((r.label, r.shown_value, r.unit, r.detail) for r in findings)))
        for fig in files["figures"]:
            B.append(Figure(os.path.relpath(fig["file"], out), fig["caption"]))
        for key, tab in res.get("tables", {}).items():
            csvname = f"data/{name}_{key}.csv"
            B.append(Heading(f"Table: {tab['caption']}", 3))
            n = len(tab["rows"])
            shown = tab["rows"] if n <= 40 else tab["rows"][:12]
            B.append(Table(tuple(tab["columns"]),
                           tuple(tuple(C.fmt(v, 4) for v in row) for row in shown)))
            B.append(Paragraph(md(f"{'All' if n <= 40 else 'First 12 of'} {n} rows; data: ",
                                  link(csvname, csvname), ".")))
        parts = ["Data: "]
        for i, p in enumerate(os.path.relpath(p, out) for p in files["data"]):
            parts += [", "] * (i > 0) + [link(p, p)]
        vtus = [os.path.relpath(p, out) for p in files["vtu"]]
        if vtus:
            parts.append(". ParaView: ")
            for i, p in enumerate(vtus):
                parts += [", "] * (i > 0) + [link(p, p)]
        parts.append(f". Timings: run {res['timings']['run_s']:.1f} s, figures "
                     f"{res['timings']['plot_s']:.1f} s.")
        if res.get("notes"):
            parts.append(" Notes: " + "; ".join(res["notes"]))
        B.append(Paragraph(md(*parts)))
    B.append(Heading(limitations))
    items = list(KNOWN_BEHAVIOUR)
    if failures["exceptions"]:
        items.append(f"{failures['exceptions']} solve(s) raised an arithmetic error inside the "
                     "compiled solver (a solver bug); the affected sweep was redone point by "
                     "point and those solves are recorded as failed (status "
                     f"{int(Status.EXCEPTION)}, see the sweep file's 'exceptions' attribute).")
    B.append(BulletList(tuple(items)))
    B.append(Heading(prov_title))
    B.append(CodeBlock(io.dumps(prov, indent=1)))
    return B


# ---------------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------------

def run_cli(argv=None, prog="python -m validation.report"):
    """``mdrflash report`` (and ``python -m validation.report``): parse ``argv``, build the
    report, print its path; exit code 0 when every check passes, 1 when one fails (the
    report is written either way). Bad input raises :class:`ParameterError`."""
    from mdrflash.cli import Parser
    p = Parser(prog=prog, description="Run every validation script (Figs. 4-8 of Heise 2015 "
               "and the checks) and write DIR/index.html (self-contained), DIR/report.md, the "
               "data behind every figure (NetCDF/CSV), ParaView files and provenance. Exit "
               "code 0 when every check passes, 1 otherwise.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--quick", action="store_true",
                   help="fewer realisations and grid points, same code path (one process: "
                        "about 3.5 min with the numba kernels compiled, ~8 min for a first run)")
    g.add_argument("--full", action="store_true",
                   help="paper scale (200 realisations, 16 x 16 maps); sweeps are checkpointed "
                        "in DIR/data/sweeps and resumed by a rerun")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--workers", type=int, default=None,
                   help="processes for the sweeps (default: 1 with --quick, all cores with --full)")
    p.add_argument("--only", action="append", metavar="SCRIPT",
                   help="run only this validation script (repeatable), e.g. fig5_mean_temperature")
    args = p.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    res = build_report(args.out, quick=args.quick, workers=args.workers, only=args.only)
    print(f"mdrflash report: {res['checks_passed']} checks passed, {res['checks_failed']} failed; "
          f"{res['wall_s']:.1f} s", file=sys.stderr)
    print(res["index"])
    return 0 if res["checks_failed"] == 0 else 1


def main(argv=None):
    """``python -m validation.report``: :func:`run_cli`, bad input as one line on stderr
    (exit code 2)."""
    try:
        return run_cli(argv)
    except ParameterError as exc:
        print(f"validation.report: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
