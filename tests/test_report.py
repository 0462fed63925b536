"""``mdrflash report --quick``: the files, the numbers behind the headline, provenance.

The quick report is built once per session (``report_dir``). Its headline numbers must equal
``data/checks.csv`` (full precision) as printed, and several of them are recomputed here
independently from the NetCDF/CSV files behind them; every referenced image and data file
must exist; every output carries provenance.
"""

import json
import re

import numpy as np
import pytest

import validation
import mdrflash as m
from mdrflash import analytic, paper
from mdrflash.cli import main
from validation import _common as C
from validation.report import (CheckRow, Figure, Heading, Paragraph, Table, code, escape, link,
                               md, read_csv, to_html, to_markdown)

COMMIT = re.compile(r"[0-9a-f]{40}(-dirty)?")


@pytest.fixture(scope="session")
def report_dir(quick_report):
    """``mdrflash report --quick``'s output directory and exit code (``conftest.quick_report``,
    shared with tests/test_validation.py)."""
    out, code, _ = quick_report
    return out, code


@pytest.fixture(scope="session")
def checks(report_dir):
    out, _ = report_dir
    rows = json.loads((out / "data" / "checks.json").read_text())["rows"]
    return {(r["script"], r["name"]): r for r in rows}


def _headline_table(text):
    """Rows of the markdown verdict table: (label, value, criterion, verdict, detail, ref)."""
    sec = text.split("## Headline verdicts", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in sec.splitlines():
        if line.startswith("| ") and not line.startswith("| Check"):
            cells = [_unescape(c.strip()) for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            rows.append(cells)
    return rows


def _unescape(text):
    """CommonMark backslash escapes undone (the report escapes plain text)."""
    return re.sub(r"\\([!-/:-@\[-`{-~])", r"\1", text)


def test_exit_code_and_files(report_dir):
    out, code = report_dir
    assert code == 0  # every check passes
    for f in ("index.html", "report.md", "provenance.json", "data/checks.csv",
              "data/checks.json"):
        assert (out / f).is_file(), f
    assert list((out / "data" / "sweeps").glob("*.nc"))
    assert list((out / "vtu").glob("*.vtu"))


def test_solve_counts_per_scheme(report_dir):
    """The first screen counts the sweep solves and the excluded ones for each scheme."""
    out, _ = report_dir
    first = (out / "report.md").read_text().split("## Contents", 1)[0]
    counts = re.findall(r"\[(paper|continuum)\] (\d+) solves in (\d+) sweeps; excluded from the "
                        r"means \(counted and shown per point\): (\d+)", _unescape(first))
    assert [c[0] for c in counts] == ["paper", "continuum"]
    from mdrflash.sweep import open_results
    per = {"paper": [0, 0], "continuum": [0, 0]}
    for f in (out / "data" / "sweeps").glob("*.nc"):
        ds = open_results(f)
        key = "continuum" if f.stem.endswith("_continuum") else "paper"
        per[key][0] += int(ds["converged"].size)
        per[key][1] += int(C.failed(ds).sum())
    for scheme, n, _, excluded in counts:
        assert [int(n), int(excluded)] == per[scheme]
    assert "[paper] is the paper's site scheme" in _unescape(first)


def test_timings_are_recorded(report_dir):
    """The run's wall time and every script's timings are in its provenance, and they add up:
    the scripts run one after the other inside the run (no bound on the times themselves: a
    test must not depend on the machine's load; the quick run's time, stated in --quick's
    help, is measured by running the README's command, not here)."""
    out, _ = report_dir
    tim = json.loads((out / "provenance.json").read_text())["timings"]
    scripts = [v for k, v in tim.items() if k != "wall_s"]
    assert len(scripts) == len(validation.SCRIPTS)
    for t in scripts:
        assert 0.0 < t["plot_s"] < t["total_s"]
    assert sum(t["total_s"] for t in scripts) <= tim["wall_s"]


def test_headline_equals_checks_file(report_dir, checks):
    out, _ = report_dir
    rows = _headline_table((out / "report.md").read_text())
    assert len(rows) >= 10
    csv_rows = {}
    _, cols, body = read_csv(out / "data" / "checks.csv")
    for r in body:
        d = dict(zip(cols, r))
        csv_rows[(d["script"], d["name"])] = d
    for label, value, _crit, verdict, detail, ref in rows:
        script, name = ref.split("/")
        r = checks[(script, name)]
        assert label == r["label"] and detail == r["detail"]
        assert value == C.fmt(r["value"], r["digits"])
        assert float(csv_rows[(script, name)]["value"]) == r["value"]  # CSV = JSON, full precision
        if value != "nan":  # the printed number is the stored one, rounded
            assert float(value) == pytest.approx(r["value"], rel=10 ** (1 - r["digits"]),
                                                 abs=1e-300)
        assert verdict == ("INFO" if r["kind"] == "finding" else
                           ("PASS" if r["passed"] else "FAIL"))
    # the first screen of the HTML holds the same verdict table
    html = (out / "index.html").read_text()
    first = html.split('<h2 id="contents">', 1)[0]
    for label, value, _crit, verdict, detail, ref in rows:
        assert f"<td>{value}</td>" in first and ref in first


def test_headline_numbers_recomputed_from_data(report_dir, checks):
    import xarray as xr

    from mdrflash.sweep import open_results
    out, _ = report_dir
    d = out / "data"
    # Eq. 55 in full contact, from the raw isothermal sweep and the library formula
    iso = open_results(d / "sweeps" / "fig5_isothermal.nc")
    lam = 1e-4
    k = 4 * paper.SHEAR_MODULUS * paper.DX
    tau0 = paper.VISCOSITY / paper.SHEAR_MODULUS
    v0 = iso["vbar"] * paper.DX / tau0
    eq55 = xr.apply_ufunc(np.vectorize(lambda v, g: analytic.full_contact_mean_temperature(
        k, tau0, v, g, lam, paper.DX)), v0, iso["rms_slope"])
    full = (iso["contact_fraction"] == 1.0) & (eq55 >= 1e-3 * paper.T0)
    dev = float(abs(iso["dT_mean"] / eq55 - 1).where(full).max())
    assert dev == pytest.approx(checks[("fig5_mean_temperature", "isothermal_eq55")]["value"],
                                rel=1e-6, abs=1e-15)
    # v̄² slope: the slopes table
    _, cols, body = read_csv(d / "fig5_mean_temperature_slopes.csv")
    for scheme in ("paper", "continuum"):
        slopes = [float(r[cols.index("slope_full_thermal")]) for r in body
                  if r[cols.index("scheme")] == scheme]
        name = "v2_slope" + ("" if scheme == "paper" else "_continuum")
        assert max(abs(s - 2) for s in slopes) == checks[("fig5_mean_temperature", name)]["value"]
    # μ drop at v̄ = 10, F̄ = 5
    pts = xr.load_dataset(d / "check_thermal_friction_points.nc", engine="h5netcdf")
    drop = -100 * float(pts["mu_change"].sel(vbar=10.0, Fbar=5.0))
    assert drop == checks[("check_thermal_friction", "mu_drop_headline")]["value"]
    # collapse
    col = xr.load_dataset(d / "check_collapse_diffs.nc", engine="h5netcdf")
    assert float(col["max_rel_diff"].max()) == checks[("check_collapse", "collapse")]["value"]
    # FEM limits
    fem = xr.load_dataset(d / "check_fem_winkler_table.nc", engine="h5netcdf")
    assert fem.attrs["pe_limit_1pct"] == checks[("check_fem_winkler", "pe_1pct")]["value"]
    assert fem.attrs["pe_limit_5pct"] == checks[("check_fem_winkler", "pe_5pct")]["value"]
    # flash maximum of Fig. 6
    f6 = xr.load_dataset(d / "fig6_flash_map_map.nc", engine="h5netcdf")
    assert float(f6["flash_mean"].max()) == checks[("fig6_flash_map", "flash_max")]["value"]
    reliable = f6["flash_mean"].where(f6["failed_fraction"] <= 0.1)
    assert float(reliable.max()) == checks[("fig6_flash_map", "flash_max_reliable")]["value"]
    # exponents vs Eq. 58
    ex = xr.load_dataset(d / "fig8_exponents_exponents.nc", engine="h5netcdf")
    m = max(float(abs(ex[f"{k_}_diff"]).max()) for k_ in ("beta_T", "alpha_T", "beta_N", "alpha_N"))
    assert m == checks[("fig8_exponents", "max_diff_all")]["value"]
    # energy residual of the paper model, from the raw sweep
    pw = open_results(d / "sweeps" / "power_models.nc")
    ok = C.usable(pw)
    er = float(pw["energy_residual"].sel(power="paper").where(ok.sel(power="paper")).mean())
    assert er == pytest.approx(checks[("check_power_models", "residual_paper_mean")]["value"],
                               rel=1e-12)


def test_continuum_numbers_recomputed_from_data(report_dir, checks):
    """The continuum section's verdicts from the raw sweeps and data files: the energy
    identity of every state of the map (paper power: residual + E_free/(F_x v0) = 0), zero
    excluded solves on the map and cuts (thermal runaways, which have no state, apart), the
    refinement invariance and the coupling study's
    largest β_T."""
    import xarray as xr

    from mdrflash.sweep import open_results
    out, _ = report_dir
    d = out / "data"
    tau0 = paper.VISCOSITY / paper.SHEAR_MODULUS
    worst = 0.0
    for name in ("map_continuum", "vbar_cut_continuum", "Fbar_cut_continuum"):
        ds = open_results(d / "sweeps" / f"{name}.nc")
        # every solve has its state, or none exists (a thermal runaway: no_temperature)
        runaway = ds["status"] == int(m.Status.NO_TEMPERATURE)
        assert int((C.failed(ds) & ~runaway).sum()) == 0
        work = ds["tangential_force"] * ds["vbar"] * paper.DX / tau0
        ident = abs(ds["energy_residual"] + ds["released_power"] / work)
        kappa = abs(ds["indentation"]) / (ds["vbar"] * paper.DX * ds["rms_slope"])
        worst = max(worst, float((ident / np.maximum(1.0, kappa)).max()))
    assert worst <= checks[("check_continuum", "energy_balance")]["value"] * (1 + 1e-12)
    assert checks[("check_continuum", "energy_balance")]["passed"] is True
    assert checks[("check_continuum", "no_excluded_solve")]["value"] == 0.0
    disc = xr.load_dataset(d / "check_discretisation_solves.nc", engine="h5netcdf")
    iso = disc.sel(scheme="continuum", solve="isothermal")
    dev = float(abs(iso["mu"] / iso["mu"].sel(r=1) - 1).max())
    assert dev <= checks[("check_discretisation", "continuum_invariance")]["value"] * (1 + 1e-12)
    cp = [xr.load_dataset(d / f"check_coupling_exponents{s}.nc", engine="h5netcdf")
          for s in ("", "_continuum")]
    bt = max(float(e["beta_T_exponent"].where(e["hurst"] <= 0).max()) for e in cp)
    assert bt == checks[("check_coupling", "beta_T_rough_max")]["value"]


def test_referenced_files_exist(report_dir):
    out, _ = report_dir
    md = (out / "report.md").read_text()
    # alt texts may hold escaped brackets ("\[paper\]")
    imgs = re.findall(r"!\[(?:\\.|[^\]\\])*\]\(([^)]+)\)", md)
    assert len(imgs) >= 16
    for p in imgs:
        assert (out / p).is_file(), p
        assert (out / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    links = [p for p in re.findall(r"\]\(([^)#][^)]*)\)", md) if not p.startswith("http")]
    for p in links:
        assert (out / p).exists(), p
    html = (out / "index.html").read_text()
    srcs = re.findall(r'<img [^>]*src="([^"]+)"', html)
    assert len(srcs) == len(imgs)
    assert all(s.startswith("data:image/png;base64,") for s in srcs)  # self-contained


def test_provenance_everywhere(report_dir):
    import xarray as xr
    from PIL import Image
    out, _ = report_dir
    prov = json.loads((out / "provenance.json").read_text())
    for key in ("version", "git_commit", "command", "created", "parameters", "timings"):
        assert key in prov
    first = (out / "report.md").read_text().split("\n## ", 1)[0]
    assert COMMIT.fullmatch(prov["git_commit"])
    assert prov["git_commit"] in first and prov["version"] in first and "wall time" in first
    for nc in (out / "data").glob("*.nc"):
        p = json.loads(xr.open_dataset(nc, engine="h5netcdf").attrs["provenance"])
        # (the commit itself may move while the report runs in a shared work tree)
        assert COMMIT.fullmatch(p["git_commit"]) and p["version"] == prov["version"]
        assert p["parameters"]["script"] and "run_s" in p["timings"]
    for f in (out / "data").glob("*.csv"):
        head = [line for line in f.read_text().splitlines() if line.startswith("#")]
        assert any(COMMIT.fullmatch(line[len("# git_commit: "):]) for line in head
                   if line.startswith("# git_commit: ")), f
        assert any(line.startswith("# parameters: ") for line in head), f
    for png in (out / "figures").glob("*.png"):
        if (out / "figures" / (png.name + ".json")).exists():
            continue  # the FEM rendering: provenance in its sidecar (fem_reference.export)
        info = Image.open(png).info
        p = json.loads(info["Description"])
        assert COMMIT.fullmatch(p["git_commit"]) and p["parameters"]["script"], png


def test_chain_states_vtu(report_dir):
    import meshio
    out, _ = report_dir
    files = sorted((out / "vtu").glob("fig6_flash_map_*.vtu"))
    assert len(files) == 6  # three states per scheme
    schemes = sorted(json.loads(f.with_name(f.name + ".json").read_text())["state"]["scheme"]
                     for f in files)
    assert schemes == ["continuum"] * 3 + ["paper"] * 3
    m = meshio.read(files[0])
    assert m.points.shape == (paper.N, 3)
    for key in ("w", "f", "p", "T", "contact", "indentation"):
        assert key in m.point_data
    side = json.loads(files[0].with_name(files[0].name + ".json").read_text())
    assert side["state"]["converged"] is True and COMMIT.fullmatch(side["git_commit"])
    fem = sorted((out / "vtu").glob("check_fem_winkler_*.vtu"))
    assert len(fem) == 2 and "temperature" in meshio.read(fem[0]).point_data


@pytest.mark.parametrize("argv", [["report", "--quick"], ["report", "--quick", "--full", "--out", "x"],
                                  ["report", "--out", "x"]])
def test_cli_usage_errors(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mdrflash: error:")


def test_cli_bad_values(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("")
    assert main(["report", "--quick", "--out", str(f)]) == 2
    assert main(["report", "--quick", "--out", str(tmp_path / "r"), "--only", "nope"]) == 2
    assert main(["report", "--quick", "--out", str(tmp_path / "r"), "--workers", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(e.startswith("mdrflash: error:") for e in err)


# ------------------------------------------------------------------------------ rendering
# (no report run: the typed blocks through Markdown and markdown-it-py)

PLAIN = ["λ* = 1e-6 W/(m K) and p_i, w_{i+1}, 2*a*b, _x_, [t](u), `c`, a <b> c, x | y, \\",
         "max |slope − 2| <= tol", "fig5_mean_temperature/isothermal_eq55"]


@pytest.mark.parametrize("text", PLAIN)
def test_plain_text_survives_markdown_and_html(text, tmp_path):
    """Plain text is escaped: the HTML shows exactly the text (no emphasis, links, code)."""
    import html as H
    from markdown_it import MarkdownIt
    body = MarkdownIt("commonmark").render(md(text))
    assert body == f"<p>{H.escape(text, quote=False)}</p>\n"
    assert _unescape(escape(text)) == text
    page = to_html(to_markdown([Table(("a",), ((text,),))]), tmp_path, "t")
    assert f"<td>{H.escape(text, quote=False)}</td>" in page


def test_blocks_to_html_ids_verdicts_and_embedded_figures(tmp_path):
    png = b"\x89PNG\r\n\x1a\n" + b"0" * 20
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "f.png").write_bytes(png)
    rows = [CheckRow("s", "check", "a", "label a", 1.5, passed=True, tolerance=0.1,
                     criterion="x <= tol"),
            CheckRow("s", "check", "b", "label b", 2.5, passed=False, tolerance=0.1),
            CheckRow("s", "finding", "c", "label c", 3.5, unit="K")]
    blocks = [Heading("Report (quick)", 1), Paragraph(md("see ", link("data", "data/x.csv"),
                                                          " and ", code("a_b"))),
              Heading("Headline verdicts"),
              Table(("Check", "Value", "Verdict"), tuple((r.label, r.shown_value, r.verdict)
                                                         for r in rows)),
              Heading("Checks", 3), Heading("Checks", 3), Figure("figures/f.png", "a figure")]
    text = to_markdown(blocks)
    assert "[data](data/x.csv)" in text and "`a_b`" in text and "![a figure](figures/f.png)" in text
    page = to_html(text, tmp_path, "Report")
    assert '<h1 id="report-quick">' in page and '<h2 id="headline-verdicts">' in page
    assert '<h3 id="checks">' in page and '<h3 id="checks-1">' in page  # repeated: numbered
    assert [r.verdict for r in rows] == ["PASS", "FAIL", "INFO"]
    for v in ("PASS", "FAIL", "INFO"):
        assert f'<td class="{v}">{v}</td>' in page
    assert '<a href="data/x.csv">data</a>' in page and "<code>a_b</code>" in page
    import base64
    assert f'src="data:image/png;base64,{base64.b64encode(png).decode()}"' in page
    assert "figures/f.png" in page  # the caption still links the file
