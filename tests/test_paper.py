"""The paper's set-up is defined once (mdrflash.paper); every user agrees with it."""

import dataclasses
import os

import pytest

from mdrflash import Material, paper
from mdrflash.sweep import load_sweeps

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_paper_full_toml_equals_paper_sweeps():
    from_file = load_sweeps(os.path.join(ROOT, "examples", "paper_full.toml"))
    assert from_file == paper.paper_sweeps()
    assert [c.config_hash() for c in from_file] == [c.config_hash() for c in paper.paper_sweeps()]


def test_the_full_report_runs_the_paper_set():
    """The validation report's map and cuts at full scale are the paper set itself; the quick
    report's are the paper's quick variants (same code path)."""
    from validation.fig4_friction_map import map_config
    from validation.fig7_cuts import configs
    full = [map_config(False), *configs(False).values()]
    assert full == paper.paper_sweeps()
    quick = [map_config(True), *configs(True).values()]
    assert quick == paper.quick_sweeps()
    assert map_config(False, isothermal=True) == dataclasses.replace(
        paper.paper_sweeps()[0], name="map_isothermal", isothermal=True)


def test_material_defaults_and_set_up_values():
    m = Material(paper.SHEAR_MODULUS, paper.VISCOSITY)
    assert m.T0 == paper.T0 and m.activation == paper.ACTIVATION
    p = paper.material()
    assert p.lambda_star == paper.LAMBDA_STAR
    assert p.relaxation_time == pytest.approx(1e-2, rel=1e-15)        # τ0 = η0/G = 10 ms
    assert paper.stiffness() == pytest.approx(4 * 1e6 * 2e-6, rel=1e-15)  # k = 4 G dx
    # Λ = G h²/(λ* τ0 T0) ≈ 0.33 (the flash scale of Fig. 6)
    Lam = paper.SHEAR_MODULUS * paper.RMS_HEIGHT ** 2 / (
        paper.LAMBDA_STAR * p.relaxation_time * paper.T0)
    assert Lam == pytest.approx(1 / 3, rel=1e-12)


def test_grids_have_exact_ends_and_decades():
    v = paper.vbar_grid()
    assert len(v) == paper.N_GRID and (v[0], v[-1]) == paper.VBAR_RANGE
    assert 0.1 in v and 1.0 in v
    H = paper.hurst_grid()
    assert len(H) == paper.N_HURST and (H[0], H[-1]) == paper.HURST_RANGE and 0.0 in H
    assert set(paper.QUICK_CUTS["hurst"]) <= set(H)
