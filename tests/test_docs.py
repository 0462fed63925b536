"""The documentation: equation anchors, the anchor table, citations from code, the API list,
and (slow, needs the ``docs`` extra) the Sphinx build with warnings as errors.

The fast checks read the Markdown and Python sources as text: no Sphinx, no imports of the
package, so they run in the default suite. Conventions they enforce are written down in
``docs/contributing.md`` ("Adding an equation", "Citing the model from code").
"""

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
MODEL = DOCS / "model"
TABLE = MODEL / "equations.md"
API_INDEX = DOCS / "api" / "index.md"
PACKAGES = ("mdrflash", "fem_reference", "validation")

ANCHOR = r"eq-[a-z0-9]+(?:-[a-z0-9]+)*"
# label, caption (rubric) and the display block, in exactly this shape
LABELLED = re.compile(r"^\((" + ANCHOR + r")\)=\n:::\{rubric\} (.+)\n:::\n\n\$\$\n", re.M)
LABEL_LINE = re.compile(r"^\(([^()\s]+)\)=[ \t]*$", re.M)
DISPLAY_OPEN = re.compile(r"^\$\$\n", re.M)
CAPTION = re.compile(r"^(.*\S) \(([^()]*)\)$")
ROW = re.compile(r"^\| \{ref\}`(" + ANCHOR + r") <(" + ANCHOR + r")>` \| (.+?) \| (.+?) \| "
                 r"\[[^\]]+\]\(([a-z0-9-]+)\.md\) \|$")
CITATION = re.compile(r":ref:`(?:[^`<]*<)?(" + ANCHOR + r")>?`")


def _model_pages():
    return sorted(p for p in MODEL.glob("*.md") if p.name not in ("index.md", "equations.md"))


def _strip_fences(text):
    """Text with fenced code blocks blanked (examples of the syntax are not definitions)."""
    return re.sub(r"^(`{3,}|~{3,}).*?^\1[ \t]*$", "", text, flags=re.M | re.S)


def _definitions():
    """{anchor: (page stem, caption)} from the model pages; duplicates fail here."""
    defs = {}
    for page in _model_pages():
        for label, caption in LABELLED.findall(page.read_text(encoding="utf-8")):
            assert label not in defs, f"{label} defined on {defs[label][0]} and {page.stem}"
            defs[label] = (page.stem, caption)
    return defs


def _split_caption(caption):
    """``"Site force (Eqs. 13, 47)"`` -> ``("Site force", "Eqs. 13, 47")``; no number -> —."""
    m = CAPTION.match(caption)
    return (m.group(1), m.group(2)) if m else (caption, "—")


def test_every_display_equation_has_exactly_one_anchor():
    seen = {}
    for page in _model_pages():
        text = page.read_text(encoding="utf-8")
        labelled = LABELLED.findall(text)
        n_labels = len([lab for lab in LABEL_LINE.findall(text) if lab.startswith("eq-")])
        n_displays = len(DISPLAY_OPEN.findall(text)) // 2  # an opening and a closing line
        assert len(DISPLAY_OPEN.findall(text)) % 2 == 0, f"{page.name}: unbalanced $$"
        assert n_labels == len(labelled), (
            f"{page.name}: {n_labels - len(labelled)} eq- label(s) not followed by a rubric "
            "and a $$ block in the shape of docs/contributing.md")
        assert n_displays == len(labelled), (
            f"{page.name}: {n_displays} display equations but {len(labelled)} anchors")
        for label, _ in labelled:
            assert label not in seen, f"{label} defined on {seen[label]} and {page.name}"
            seen[label] = page.name
    assert len(seen) >= 50  # §1-§9 of PHYSICS.md; a parser that matches nothing must fail


def test_labels_are_unique_across_all_pages():
    labels = {}
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts:
            continue
        for label in LABEL_LINE.findall(_strip_fences(page.read_text(encoding="utf-8"))):
            assert label not in labels, f"label {label} on {labels[label]} and {page}"
            labels[label] = page
    assert any(lab.startswith("eq-") for lab in labels)


def test_anchor_table_and_pages_agree():
    defs = _definitions()
    rows = {}
    for line in TABLE.read_text(encoding="utf-8").splitlines():
        if not line.startswith("| {ref}"):
            continue
        m = ROW.match(line)
        assert m, f"malformed row in equations.md: {line}"
        anchor, target, meaning, paper, page = m.groups()
        assert anchor == target, f"row links {target} but names {anchor}"
        assert anchor not in rows, f"{anchor} listed twice in equations.md"
        rows[anchor] = (meaning, paper, page)
    missing = sorted(set(defs) - set(rows))
    unknown = sorted(set(rows) - set(defs))
    assert not missing, f"anchors missing from equations.md: {missing}"
    assert not unknown, f"rows of equations.md without an anchor on a model page: {unknown}"
    for anchor, (meaning, paper, page) in rows.items():
        def_page, caption = defs[anchor]
        assert page == def_page, f"{anchor}: table says {page}.md, defined on {def_page}.md"
        assert (meaning, paper) == _split_caption(caption), (
            f"{anchor}: table ({meaning!r}, {paper!r}) differs from the caption {caption!r}")


def test_table_rows_follow_page_order():
    """The table reads like the model: pages in toctree order, equations in page order."""
    index = (MODEL / "index.md").read_text(encoding="utf-8")
    toc = re.search(r"```\{toctree\}\n(.*?)```", index, re.S).group(1).splitlines()
    order = [s.strip() for s in toc
             if s.strip() and not s.strip().startswith(":") and s.strip() != "equations"]
    assert sorted(order) == sorted(p.stem for p in _model_pages())
    expected = [lab for stem in order
                for lab, _ in LABELLED.findall((MODEL / f"{stem}.md").read_text(encoding="utf-8"))]
    listed = [m.group(1) for m in map(ROW.match, TABLE.read_text(encoding="utf-8").splitlines())
              if m]
    assert listed == expected


def test_code_cites_only_existing_anchors():
    defs = _definitions()
    bad = []
    for pkg in PACKAGES + ("tests", "benchmarks", "examples"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            for anchor in CITATION.findall(path.read_text(encoding="utf-8")):
                if anchor not in defs:
                    bad.append(f"{path.relative_to(ROOT)}: {anchor}")
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts:
            continue
        text = _strip_fences(page.read_text(encoding="utf-8"))
        for anchor in re.findall(r"\{ref\}`(?:[^`<]*<)?(" + ANCHOR + r")>?`", text):
            if anchor not in defs:
                bad.append(f"{page.relative_to(ROOT)}: {anchor}")
    assert not bad, "citations of undefined equation anchors:\n" + "\n".join(bad)


def test_citation_pattern_recognises_the_documented_forms():
    text = "see :ref:`eq-site-force` and :ref:`the force <eq-force-jump>`, not eq-nothing"
    assert CITATION.findall(text) == ["eq-site-force", "eq-force-jump"]


def _public_modules(pkg):
    """Dotted names of the package and its public modules (no ``_private``, no ``__main__``)."""
    base = ROOT / pkg
    names = []
    for path in sorted(base.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts) or "__pycache__" in path.parts:
            continue
        names.append(".".join(parts))
    return names


def _api_list():
    text = API_INDEX.read_text(encoding="utf-8")
    block = re.search(r"\.\. autosummary::\n((?:   .*\n|\n)+)", text).group(1)
    return [ln.strip() for ln in block.splitlines()
            if ln.strip() and not ln.strip().startswith(":")]


def test_api_reference_lists_every_public_module_once():
    listed = _api_list()
    assert len(listed) == len(set(listed)), "a module is listed twice in docs/api/index.md"
    expected = [m for pkg in PACKAGES for m in _public_modules(pkg)]
    assert sorted(listed) == sorted(expected), (
        "docs/api/index.md must list every public module (one line each): missing "
        f"{sorted(set(expected) - set(listed))}, stale {sorted(set(listed) - set(expected))}")


_SPHINX_MODULES = ("sphinx", "myst_parser", "numpydoc", "sphinxarg")


@pytest.mark.slow
@pytest.mark.skipif(any(importlib.util.find_spec(m) is None for m in _SPHINX_MODULES),
                    reason="the docs extra is not installed: python -m pip install -e '.[docs]'")
def test_docs_build_with_warnings_as_errors(tmp_path):
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
           "-d", str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-10000:]
    page = (tmp_path / "html" / "model" / "chain.html").read_text(encoding="utf-8")
    assert 'id="eq-site-force"' in page
    api = (tmp_path / "html" / "api" / "generated" / "mdrflash.solver.html").read_text(
        encoding="utf-8")
    assert "mdrflash.solver.slide" in api
