"""Imports point down: mdrflash never imports the validation scripts; fem_reference and the
validation scripts use mdrflash only through its public modules and names."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "mdrflash"


def _imports(path):
    """Every imported module of a file (absolute, relative resolved) with the names it takes:
    ``[(module, [names])]``; nested imports (inside functions) included."""
    package = list(path.relative_to(ROOT).parts[:-1])  # a module's (or __init__'s) package
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out.append((mod, [a.name for a in node.names]))
    return out


def _py_files(folder):
    return sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


def test_the_library_has_no_import_of_validation():
    for f in _py_files(PACKAGE):
        for mod, names in _imports(f):
            assert not mod.split(".")[0].endswith("validation"), (f.name, mod)
            assert not any(n.endswith("validation") for n in names), (f.name, mod, names)


def test_only_the_report_dispatcher_names_the_validation_package():
    """The one hand-off: ``mdrflash report`` locates the validation package by name
    (mdrflash.cli.REPORT_PROVIDERS); no other module mentions it in code."""
    for f in _py_files(PACKAGE):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                    node.value in ("validation", "mdrflash_validation"):
                assert f.name == "cli.py", f


def test_importing_every_module_loads_no_validation_module():
    mods = sorted({".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
                   for p in _py_files(PACKAGE)})
    code = ("import importlib, json, sys\n"
            f"for m in {mods!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout
    loaded = json.loads(out)
    assert "mdrflash.sweep.runner" in loaded and "mdrflash.cli" in loaded
    assert not [m for m in loaded if m.split(".")[0] in ("validation", "mdrflash_validation")]


@pytest.mark.parametrize("folder", ["fem_reference", "validation"])
def test_users_of_the_core_take_public_modules_and_names(folder):
    """Neither ``mdrflash._private`` modules nor ``_private`` names of mdrflash."""
    seen = set()
    for f in _py_files(ROOT / folder):
        for mod, names in _imports(f):
            if mod.split(".")[0] != "mdrflash":
                continue
            seen.add(mod)
            assert not any(part.startswith("_") for part in mod.split(".")), (f.name, mod)
            assert not any(n.startswith("_") for n in names), (f.name, mod, names)
    if folder == "fem_reference":  # what it uses: the package's top level (slide, states,
        # the conduction module) and the provenance module
        assert seen and seen <= {"mdrflash", "mdrflash.provenance", "mdrflash.conduction"}, seen


def test_report_dispatch_finds_the_validation_package_beside_this_package():
    from mdrflash.cli import report_provider
    mod = report_provider()
    assert Path(mod.__file__).resolve().parent == ROOT / "validation"
    assert callable(mod.run_cli)
