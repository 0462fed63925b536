"""The FEM on the contacts a chain state has (:doc:`/model/heat-3d`): exact radial loads, the Pe = 0 MDR
check on real contacts, the moving disk against the exact mean, heat generated at the interface
(the parallel partition), the state cross-check with its Péclet-aware re-solve, and the
``fem-reference state`` command on files written by ``mdrflash slide --save``."""

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import mdrflash as m
from fem_reference import chain, forms, solve
from fem_reference import mesh as M
from fem_reference.cli import main
from mdrflash import conduction as C

DX = 2e-6
MAT = m.Material(1e6, 1e4, lambda_star=1e-6)


def paper_state(hurst, n=512, seed=3, **kw):
    """The paper's set-up (G = 1e6 Pa, η0 = 1e4 Pa s, dx = 2 µm, h = 1 µm, λ* = 1e-6 W/(m K))."""
    z = m.self_affine_profile(n, DX, 1e-6, hurst, seed=seed)
    return m.slide(z, DX, MAT, **{"vbar": 1.0, "Fbar": 5.0, "isothermal": False, **kw})


# --------------------------------------------------------------------------- loads


def test_radial_load_is_exact_in_total_and_equals_the_uniform_flux_bc():
    # uniform flux through the radial-flux path: the same load as bc="flux" (axisymmetric)
    a = solve.disk("radial-flux", radial_flux=forms.PolynomialRadialFlux([1.0]), align=False)
    b = solve.disk("flux")
    np.testing.assert_allclose(a.temperature_field, b.temperature_field, rtol=1e-10, atol=1e-12)
    assert a.heat_flow == pytest.approx(np.pi, rel=1e-13)  # q π a², exact
    # a step profile's singular kernels: the load's total is the line integral of q1 in 2D and 3D
    sp = C.StepProfile([0.0, 0.3, 0.8, 1.0], [2.0, -1.0, 0.5])
    r2 = solve.disk("radial-flux", radial_flux=sp)
    r3 = solve.disk("radial-flux", radial_flux=sp, method="3d", base_cells=8)
    assert r2.heat_flow == pytest.approx(sp.line_integral(), rel=1e-12)
    assert r3.heat_flow == pytest.approx(sp.line_integral(), rel=1e-12)


def test_disk_aligned_mesh_has_nodes_on_the_step_edges():
    radii = np.array([0.25, 0.6, 0.93])
    nu = M.disk_aligned_nu(40, radii, grading=2)
    assert np.all(np.diff(nu) > 0) and nu[0] == 0.0 and nu[-1] == 0.5 * np.pi
    for r in radii:
        assert np.min(np.abs(np.sin(nu) - r)) < 1e-15
    mesh = M.meridian_mesh(40, 20.0, nu=nu, mu_first=1 / 16)
    x = mesh.mesh.p[:, mesh.mesh.t]
    assert np.all(np.abs(np.linalg.det(np.moveaxis(x[:, 1:] - x[:, :1], -1, 0))) > 0)  # no degenerate cell
    assert mesh.grid.mu[1] == pytest.approx(0.5 * np.pi / 40 / 16, rel=1e-12)  # the boundary-layer step


# --------------------------------------------------------------------------- Pe = 0: FEM against T3


def test_disk_aligned_mesh_graded_towards_the_peak():
    h = 0.5 * np.pi / 40
    nu = M.disk_aligned_nu(40, [0.25, 0.6], grading=2, peak=0.6)
    c = np.arcsin(0.6)
    assert np.min(np.abs(nu - c)) == 0.0 and np.min(np.abs(np.sin(nu) - 0.25)) < 1e-15
    off = M.peak_offsets(h)
    for o in off[1:]:  # a line at each algebraic distance L (k/K)^4 on either side
        assert np.min(np.abs(nu - (c + o))) < 1e-14 and np.min(np.abs(nu - (c - o))) < 1e-14
    assert off[-1] == pytest.approx(M.PEAK_WIDTH) and np.diff(off)[-1] <= h
    mesh = M.meridian_mesh(40, 20.0, nu=nu, peak_width=M.PEAK_WIDTH)
    mu = mesh.grid.mu
    assert mu[1] > 2e-4 * h and np.all(np.diff(mu) > 0)
    assert np.all(np.diff(mu[mu <= M.PEAK_WIDTH]) <= h * (1 + 1e-12))
    x = mesh.mesh.p[:, mesh.mesh.t]
    assert np.all(np.abs(np.linalg.det(np.moveaxis(x[:, 1:] - x[:, :1], -1, 0))) > 0)
    with pytest.raises(ValueError, match="peak"):
        M.disk_aligned_nu(40, [], peak=1.5)
    with pytest.raises(ValueError, match="peak"):
        solve.disk("radial-flux", radial_flux=C.StepProfile([0.0, 1.0], [1.0]), peak="centre")
    # (a peak grading in 3D, towards a moving contact's peak circle: tests/fem/test_peak_mesh.py)


def _nodal_error(sp, at, exact, **kw):
    r = solve.disk("radial-flux", radial_flux=sp, **kw)
    d = r.disk_nodes
    k = np.argmin(np.abs(r.mesh.p[0, d] - at))
    assert abs(r.mesh.p[0, d][k] - at) < 1e-12  # the point is a node
    return abs(r.temperature_field[d][k] / exact - 1.0)


def test_cusp_value_converges_with_the_peak_grading():
    # T1 = 1/2 on |x| < 0.6 (λ = 1): T3 = 1/2 on r <= 0.6, cusp at 0.6 (docs/model/heat-3d.md)
    sp = C.StepProfile([0.0, 0.6, 1.0], [1.0, 0.0])
    graded = [_nodal_error(sp, 0.6, 0.5, base_cells=b, peak=0.6) for b in (16, 32, 64)]
    plain = [_nodal_error(sp, 0.6, 0.5, base_cells=b, peak=None) for b in (16, 32, 64)]
    order = np.log2(graded[0] / graded[-1]) / 2  # measured 1.47 (1.64, 1.30 per halving)
    order_plain = np.log2(plain[0] / plain[-1]) / 2  # measured 0.56
    assert graded[2] < graded[1] < graded[0] and order > 1.2 and order_plain < 0.8
    assert graded[-1] < 2.5e-3 < plain[-1]  # measured 0.21 % against 1.08 %


def test_rim_value_converges_with_the_peak_grading():
    # the isothermal disk's flux (T1 = 1/2 everywhere): T3 = 1/2 up to the rim
    sp = C.StepProfile([0.0, 1.0], [1.0])
    graded = [_nodal_error(sp, 1.0, 0.5, base_cells=b, peak=1.0) for b in (16, 32, 64)]
    plain = [_nodal_error(sp, 1.0, 0.5, base_cells=b, peak=None) for b in (16, 32, 64)]
    assert np.log2(graded[0] / graded[-1]) / 2 > 1.8  # measured 1.92 (1.07 without)
    assert graded[-1] < 2e-3 < plain[-1]  # measured 0.12 % against 0.85 %


@pytest.mark.parametrize("hurst", [0.0, 0.7, 2.0])
@pytest.mark.parametrize("power", ["paper", "dissipated"])
@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_fem_fed_with_chain_contact_heat_returns_t3_at_rest(hurst, power, scheme):
    # docs/model/heat-3d.md: the FEM heated by the MDR flux q3 of a real contact returns the Winkler
    # temperatures mapped by T3 (mean and maximum) within 0.5 % on the default mesh
    heat = C.chain_contacts(paper_state(hurst, power=power, scheme=scheme))
    for contact in heat.hottest(3):
        r = chain.contact_fem(contact, 0.0, MAT.lambda_star)
        w = contact.winkler_disk()
        assert r.method == "axisymmetric"
        assert r.heat_flow == pytest.approx(contact.heat_flow, rel=1e-11)
        assert r.mean_temperature == pytest.approx(w["mean_dT"], rel=5e-3)
        # the maximum sits on a cusp of T3 or at the rim; the default mesh is graded towards
        # it (StepProfile.peak_radius): measured <= 0.25 % over 36 paper-scheme contacts
        # (1.8 % without the grading)
        assert r.max_temperature == pytest.approx(w["max_dT"], rel=5e-3)


# --------------------------------------------------------------------------- Pe > 0


def test_moving_disk_mean_against_the_exact_fourier_mean():
    # 3D FEM (coarse) with a stepped flux vs the exact moving-disk mean of the same flux
    sp = C.StepProfile([0.0, 0.5, 1.0], [1.0, 0.3])
    r = solve.disk("radial-flux", peclet=1.0, radial_flux=sp, base_cells=12)
    assert r.mean_temperature == pytest.approx(sp.moving_disk_mean(1.0, 1.0), rel=1e-2)


@pytest.mark.slow
@pytest.mark.parametrize("pe", [1.0, 5.0])
def test_moving_disk_mean_default_mesh(pe):
    sp = C.StepProfile([0.0, 0.3, 0.7, 1.0], [-0.2, 1.0, 0.4])
    r = solve.disk("radial-flux", peclet=pe, radial_flux=sp)
    assert r.mean_temperature == pytest.approx(sp.moving_disk_mean(pe, 1.0), rel=4e-3)  # measured 0.26 %


class _Disk:
    """The attributes of a chain contact that the FEM needs."""

    def __init__(self, heat):
        self.heat, self.half_width, self.full_ring = heat, heat.radius, False


def test_a_peak_at_the_rim_gets_a_finer_ungraded_mesh():
    # the worst contact of the quick report (continuum H = 0, Pe = 9.16): the heat of the partly touching
    # edge segments sits on their short contact parts, the outer annulus carries 2.2-2.8x the centre's
    # q1 and the moving peak sits at the rim, 45° off the streaming axis
    ct, pe = _Disk(C.StepProfile([0.0, 0.5176, 0.7261, 1.0], [1.0, 2.8, 2.23])), 9.16
    peak, pos = C.moving_disk_peak(ct.heat, pe, 1.0, return_position=True)
    assert np.hypot(*pos) == pytest.approx(1.0, abs=1e-12) and pos[1] == pytest.approx(pos[0], rel=1e-6)
    quick = chain.peak_mesh_options(1.0, base_cells=10)  # the quick report's meshes
    assert quick == {"base_cells": 20, "peak": None}
    r, radius = chain.peak_fem(ct, pe, 1.0, **quick)
    assert radius == 1.0
    assert 0.93 < r.max_temperature / peak < 1.0  # measured 0.947 (0.970 at the full report's 32 cells)
    # the graded mesh of the same level is far off there (0.851: the peak grading on top of the grid's own
    # grading towards its rim, the focal circle, makes the rim cells flat against the azimuthal step)
    graded = chain.peak_fem(ct, pe, 1.0, **chain.peak_mesh_options(0.5, base_cells=10), peak=1.0)[0]
    assert graded.max_temperature / peak < 0.87
    assert r.mean_temperature == pytest.approx(ct.heat.moving_disk_mean(pe, 1.0), rel=0.02)


def test_peak_mesh_options_follow_the_cross_checks_meshes():
    assert chain.peak_mesh_options(0.3) == chain.PEAK_FEM
    assert chain.peak_mesh_options(1.0) == chain.RIM_PEAK_FEM
    assert chain.peak_mesh_options(0.3, base_cells=10, refine=1) == {"base_cells": 10, "n_phi": 13,
                                                                     "solver": "direct", "refine": 1}
    # a rim mesh folds refine into its cells, at most the 3D meshes' largest
    assert chain.peak_mesh_options(1.0, base_cells=16, refine=1)["base_cells"] == 45
    assert chain.peak_mesh_options(1.0, base_cells=24, refine=2)["base_cells"] == M.MAX_N_NU_3D
    # options given as None (fem-reference state without --base-cells) are the defaults: this crashed with
    # "unsupported operand type(s) for *: 'float' and 'NoneType'"
    fem = chain._FEM(MAT, {"refine": 0, "base_cells": None})
    assert fem.peak_options(0.3) == {**chain.PEAK_FEM, "refine": 0}
    assert fem.peak_options(1.0) == chain.RIM_PEAK_FEM


# --------------------------------------------------------------------------- heat generated at the interface


@pytest.mark.parametrize("l1, l2", [(1.0, 3.0), (0.2, 5.0)])
def test_interface_heat_at_rest_follows_the_parallel_law(l1, l2):
    iso = C.StepProfile([0.0, 1.0], [2.0])  # the isothermal-disk distribution, Q = 4 W
    r = solve.interface_heat(l1, l2, iso)
    assert r.heat_flow == pytest.approx(4.0, rel=1e-12)
    assert r.heat_flow_1 / r.heat_flow == pytest.approx(l1 / (l1 + l2), rel=1e-9)  # exact split
    # Q = 4 a ΔT (λ1 + λ2): the interface is isothermal at Q/(4 a (λ1 + λ2))
    assert r.mean_temperature == pytest.approx(4.0 / (4.0 * (l1 + l2)), rel=3e-3)
    assert r.max_temperature == pytest.approx(r.mean_temperature, rel=3e-3)
    single = solve.disk("radial-flux", radial_flux=iso, conductivity=l1 + l2, align=False)
    assert r.mean_temperature == pytest.approx(single.mean_temperature, rel=1e-9)


def test_interface_heat_with_an_insulating_counter_body_is_the_single_body():
    iso = C.StepProfile([0.0, 1.0], [2.0])
    for pe in (0.0, 1.0):
        two = solve.interface_heat(1.0, 1e-9, iso, peclet=pe, base_cells=10 if pe else None)
        one = solve.disk("radial-flux", peclet=pe, radial_flux=iso, base_cells=10 if pe else None, align=False)
        assert two.heat_flow_1 / two.heat_flow == pytest.approx(1.0, abs=1e-8)
        assert two.mean_temperature == pytest.approx(one.mean_temperature, rel=1e-7)
        assert two.max_temperature == pytest.approx(one.max_temperature, rel=1e-7)


def test_interface_heat_moving_elastomer_takes_more_heat():
    iso = C.StepProfile([0.0, 1.0], [2.0])
    r = solve.interface_heat(1.0, 3.0, iso, peclet=1.0, base_cells=10)
    assert r.heat_flow_1 + r.heat_flow_2 == pytest.approx(r.heat_flow, rel=1e-12)
    assert r.heat_flow_1 / r.heat_flow > 0.25  # at rest it takes λ1/(λ1 + λ2) = 1/4
    # the parallel law with the elastomer's fixed-heat factor: within a few % (measured 0.4 %)
    g = C.peclet_conductance_factor(1.0, profile=iso)
    assert r.mean_temperature == pytest.approx(4.0 / (4.0 * (1.0 * g + 3.0)), rel=0.03)


# --------------------------------------------------------------------------- state cross-check, CLI

ROOT = Path(__file__).resolve().parents[2]
#: coarse 3D meshes for the cross-check tests (the default mesh is exercised by the slow tests)
COARSE = {"base_cells": 10}


def run_module(*argv):
    """``python -m <argv>`` in a subprocess with this tree first on the path."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", *argv], capture_output=True, text=True, env=env, timeout=600,
                          check=False)


def save_with_cli(path, scheme="paper", n=256, extra=()):
    """A state written by ``python -m mdrflash.cli slide ... --save`` (paper set-up, thermal)."""
    zfile = path.with_suffix(".npy")
    np.save(zfile, m.self_affine_profile(n, DX, 1e-6, 0.7, seed=3))
    p = run_module("mdrflash.cli", "slide", "--profile", str(zfile), "--dx", str(DX), "--shear-modulus", "1e6",
                   "--viscosity", "1e4", "--vbar", "1", "--Fbar", "5", "--lambda-star", "1e-6", "--scheme", scheme,
                   *extra, "--save", str(path))
    assert p.returncode == 0, p.stderr
    return path


@pytest.fixture(scope="module")
def state_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("states")
    return {scheme: save_with_cli(d / f"{scheme}.npz", scheme) for scheme in ("paper", "continuum")}


def resolved(state, kappa):
    """The Péclet-aware chain of a state, solved here independently of fem_reference."""
    return m.slide(state.profile, state.dx, state.material.with_(diffusivity=kappa),
                   **{**state.inputs, "conductance": "peclet"})


@pytest.mark.parametrize("scheme", ["paper", "continuum"])
def test_state_cli_end_to_end_on_a_saved_state(state_files, tmp_path, scheme):
    kappa = 1e-9  # Pe = v0 a/(2κ) = 0.4 .. 2 for the contacts of these states
    p = run_module("fem_reference.cli", "state", str(state_files[scheme]), "--diffusivity", str(kappa),
                   "--contacts", "hottest:2", "--json", "--vtu", str(tmp_path), "--base-cells", "10")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert {"version", "git_commit", "parameters", "timings", "contacts", "chains", "fem_model"} <= set(d)
    assert d["parameters"]["state"]["scheme"] == scheme and d["scheme"] == scheme
    assert d["chains"]["winkler"]["source"] == "state"
    assert d["chains"]["peclet_aware"]["source"] == "re-solve" and d["chains"]["peclet_aware"]["converged"]
    assert 0.0 <= d["heat_outside_contacts_fraction"] < 1.0
    # the Péclet-aware numbers are those of the re-solved chain's own contacts (solved here again)
    st = m.load_state(state_files[scheme])
    re = resolved(st, kappa)
    heat = C.chain_contacts(re)
    assert d["chains"]["peclet_aware"]["iterations"] == re.iterations
    assert len(d["contacts"]) == 2
    for c in d["contacts"]:
        assert c["peclet"] > 0 and c["fem"]["method"] == "3d"
        assert {"mean_dT", "max_dT"} <= set(c["fem"]) and {"mean_dT", "max_dT"} <= set(c["winkler"])
        pa = c["peclet_aware"]
        assert pa["converged"] and pa["match"] in ("same", "changed")
        twin = min(heat.contacts, key=lambda ct: abs(ct.centre - pa["centre"]))
        w = twin.winkler_disk()
        assert pa["mean_dT"] == pytest.approx(w["mean_dT"], rel=1e-12)
        # the maximum is the chain's peak (the moving disk's maximum of its own heat); the T3 maximum
        # of its site temperatures (one mean factor per contact) is kept beside it
        assert pa["max_dT"] == pytest.approx(twin.moving_peak(st.velocity, kappa, st.material), rel=1e-12)
        assert pa["max_dT_mean_factor"] == pytest.approx(w["max_dT"], rel=1e-12)
        assert pa["max_dT"] > pa["max_dT_mean_factor"]
        # every site of the contact carries the contact's factor (continuum: each segment with a contact part,
        # pointwise temperatures, no ramp of partial segments; to the fixed point's tolerance)
        np.testing.assert_allclose(re.peclet_factor[twin.sites], pa["factor"], rtol=0,
                                   atol=m.solver.PECLET_TOL * np.max(re.peclet_factor) * 10)
        assert pa["factor"] == pytest.approx(float(np.mean(re.peclet_factor[twin.sites])), rel=1e-14)
        assert pa["factor_spread"] <= m.solver.PECLET_TOL * np.max(re.peclet_factor) * 10
        # ... and that factor is the shape-aware mean ratio of the contact's own heat (table: 1e-3)
        assert pa["factor"] == pytest.approx(C.peclet_conductance_factor(pa["peclet"], profile=twin.heat), rel=2e-3)
        # either way the chain's disk mean is the exact moving-disk mean of its own heat (table: 1e-3)
        assert pa["mean_dT"] == pytest.approx(twin.heat.moving_disk_mean(pa["peclet"], st.material.lambda_star),
                                              rel=2e-3)
        assert pa["factor_rule"] == "signed"
        assert pa["factor"] > 1.0 and pa["mean_dT"] < c["winkler"]["mean_dT"]
        # the 3D half-space of the state's heat is cooler than the Winkler disk; the Péclet-aware chain
        # meets its own FEM mean (issue target 5 %; measured <= 0.3 %, coarse mesh here)
        assert c["winkler"]["fem_over_chain"]["mean"] < 0.97
        assert pa["fem_over_chain"]["mean"] == pytest.approx(1.0, abs=0.05)
        assert pa["fem"]["heat"] == ("state's contact" if pa["same_heat"] else "own contact")
        assert pa["fem"]["heat_flow"] == pytest.approx(pa["heat_flow"], rel=1e-10)
    assert sorted(Path(f).name for f in d["files"]) == ["contact_0.vtu", "contact_1.vtu"]
    assert (tmp_path / "contact_0.vtu").stat().st_size > 1000


def test_infinite_diffusivity_reproduces_the_winkler_chain(state_files):
    st = chain.load_state(state_files["paper"])
    assert isinstance(st, m.SlideResult)
    out = chain.state_crosscheck(st, 1e300, contacts="hottest:2")  # κ -> ∞: Pe -> 0, g = 1
    assert len(out["contacts"]) == 2
    for c in out["contacts"]:
        assert c["peclet"] < 1e-200 and c["fem"]["method"] == "axisymmetric"
        assert c["fem"]["mean_dT"] == pytest.approx(c["winkler"]["mean_dT"], rel=5e-3)
        pa = c["peclet_aware"]
        assert pa["match"] == "same" and pa["factor"] == 1.0 and pa["same_heat"]
        assert pa["mean_dT"] == pytest.approx(c["winkler"]["mean_dT"], rel=1e-12)
        assert pa["max_dT"] == pytest.approx(c["winkler"]["max_dT"], rel=1e-12)
        assert c["peclet_fixed_heat"]["mean_dT"] == pytest.approx(c["winkler"]["mean_dT"], rel=1e-12)
    assert out["contacts"][0]["chain_max_dT"] >= out["contacts"][1]["chain_max_dT"]  # hottest first


def test_isothermal_state_keeps_its_heat_and_shares_the_fem(tmp_path):
    # at fixed viscosity the conductance does not change the powers: same contacts, same heat,
    # T3/g exactly, and one FEM serves both chains
    st = m.slide(m.self_affine_profile(256, DX, 1e-6, 0.7, seed=3), DX, MAT, vbar=1.0, Fbar=5.0)
    out = chain.state_crosscheck(st, 1e-9, contacts="all", **COARSE)
    assert len(out["contacts"]) == out["n_contacts"] >= 2
    for c in out["contacts"]:
        pa = c["peclet_aware"]
        assert pa["match"] == "same" and pa["same_heat"] and pa["fem"] == c["fem"]
        assert pa["mean_dT"] == pytest.approx(c["winkler"]["mean_dT"] / pa["factor"], rel=1e-10)
        assert pa["max_dT_mean_factor"] == pytest.approx(c["winkler"]["max_dT"] / pa["factor"], rel=1e-10)
        assert pa["max_dT"] == pytest.approx(c["winkler"]["max_dT"] / pa["peak_factor"], rel=1e-10)
        assert pa["max_dT"] == pytest.approx(c["peclet_fixed_heat"]["max_dT_peak"], rel=1e-10)
        # with the heat fixed, the estimate is the re-solve (the factor's table against its exact form)
        assert pa["factor"] == pytest.approx(c["peclet_fixed_heat"]["factor"], rel=2e-3)


def test_a_peclet_state_is_its_own_peclet_chain_and_is_re_solved_for_winkler(tmp_path, state_files):
    kappa = 1e-9
    f = save_with_cli(tmp_path / "pe.npz", extra=("--conductance", "peclet", "--diffusivity", str(kappa)))
    out = chain.state_crosscheck(chain.load_state(f), kappa, contacts="hottest:1", **COARSE)
    assert out["chains"]["peclet_aware"]["source"] == "state" and out["chains"]["winkler"]["source"] == "re-solve"
    ref = chain.state_crosscheck(chain.load_state(state_files["paper"]), kappa, contacts="all", **COARSE)
    c = out["contacts"][0]
    twin = min(ref["contacts"], key=lambda r: abs(r["centre"] - c["winkler"]["centre"]))
    # the Winkler re-solve is the Winkler state of the other file; the Péclet state the other's re-solve
    assert c["winkler"]["mean_dT"] == pytest.approx(twin["winkler"]["mean_dT"], rel=1e-9)
    assert c["peclet_aware"]["mean_dT"] == pytest.approx(twin["peclet_aware"]["mean_dT"], rel=1e-9)
    assert c["peclet_aware"]["match"] == "self"


def test_match_contacts_same_changed_split_merged_vanished_and_the_ring_end():
    L, dx = 100.0, 1.0

    def ct(a, b):
        return SimpleNamespace(start=a, stop=b)

    ref = [ct(10, 20), ct(30, 40), ct(50, 60), ct(70, 72), ct(80, 84), ct(97, 103)]
    other = [ct(10, 20), ct(31, 34), ct(36, 40), ct(49, 73), ct(-2.5, 2.5)]
    got = chain.match_contacts(ref, other, L, dx)
    assert [g["kind"] for g in got] == ["same", "split", "merged", "merged", "vanished", "changed"]
    assert got[1]["parts"] == [2, 1] and got[1]["overlaps"] == [pytest.approx(4.0), pytest.approx(3.0)]
    assert got[2]["parts"] == [3] and got[3]["parts"] == [3]
    assert got[5]["parts"] == [4] and got[5]["overlaps"][0] == pytest.approx(5.0)  # across the ring end
    assert chain.match_contacts(ref[:1], [ct(20, 30)], L, dx)[0]["kind"] == "vanished"  # touching only
    assert chain.match_contacts(ref[:1], [ct(110, 120)], L, dx)[0]["kind"] == "same"  # one turn later


def test_split_and_vanished_contacts_of_the_re_solve(monkeypatch):
    # the re-solve's contacts altered by hand (the heat stays): the state's hottest contact split in two
    # by freeing a site in its middle, or removed altogether
    import dataclasses

    st = m.slide(m.self_affine_profile(256, DX, 1e-6, 0.7, seed=3), DX, MAT, vbar=1.0, Fbar=5.0)
    hot = C.chain_contacts(st).hottest(1)[0]
    assert hot.sites.size >= 5
    real = m.slide

    for cut, kind in ((hot.sites[hot.sites.size // 3:hot.sites.size // 3 + 1], "split"), (hot.sites, "vanished")):
        def altered(*args, cut=cut, **kw):
            r = real(*args, **kw)
            contact = r.contact.copy()
            contact[cut] = False
            return dataclasses.replace(r, contact=contact)

        monkeypatch.setattr(m, "slide", altered)
        c = chain.state_crosscheck(st, 1e-9, contacts="hottest:1", base_cells=8)["contacts"][0]
        monkeypatch.setattr(m, "slide", real)
        pa = c["peclet_aware"]
        assert pa["match"] == kind
        if kind == "vanished":
            assert pa["mean_dT"] is None and pa["max_dT"] is None
            continue
        assert len(pa["parts"]) == 2 and pa["parts"][0]["overlap"] >= pa["parts"][1]["overlap"]
        assert pa["parts"][0]["sites"] + pa["parts"][1]["sites"] == hot.sites.size - 1
        assert pa["mean_dT"] == pa["parts"][0]["mean_dT"] and pa["half_width"] < hot.half_width
        assert not pa["same_heat"] and pa["fem"]["heat"] == "own contact"


def test_a_failed_re_solve_says_so_and_reports_no_temperatures(state_files, monkeypatch):
    st = chain.load_state(state_files["paper"])
    # κ so small that every contact's Pe exceeds the Péclet chain's range: the re-solve raises
    out = chain.state_crosscheck(st, 1e-15, contacts="hottest:1")
    c = out["contacts"][0]
    rec = out["chains"]["peclet_aware"]
    assert rec["usable"] is False and rec["status"] == "error" and "clet" in rec["error"]
    assert c["peclet_aware"]["mean_dT"] is None and c["peclet_aware"]["max_dT"] is None
    assert c["fem"] is None and "PECLET_MAX" in c["fem_skipped"]
    assert c["winkler"]["mean_dT"] > 0  # the state's own numbers are still there
    # a re-solve that returns without converging (strict=False) is reported as such
    real = m.slide

    def failing(*args, **kw):
        import dataclasses

        r = real(*args, **kw)
        return dataclasses.replace(r, converged=False, status=m.Status.ITERATION_LIMIT)

    monkeypatch.setattr(m, "slide", failing)
    out = chain.state_crosscheck(st, 1e-9, contacts="hottest:1", **COARSE)
    pa = out["contacts"][0]["peclet_aware"]
    assert out["chains"]["peclet_aware"]["converged"] is False
    assert out["chains"]["peclet_aware"]["status"] == "iteration_limit"
    assert pa == {"converged": False, "status": "iteration_limit", "status_message": pa["status_message"],
                  "mean_dT": None, "max_dT": None}


def test_parallel_partition_state_uses_the_interface_heat_fem(tmp_path):
    mat = m.Material(1e6, 1e4, lambda_elastomer=0.25e-6, lambda_rigid=0.75e-6, partition="parallel")
    st = m.slide(m.self_affine_profile(256, DX, 1e-6, 0.7, seed=3), DX, mat, vbar=1.0, Fbar=5.0, isothermal=False)
    out = chain.state_crosscheck(st, 1e300, contacts="hottest:1")
    assert "interface" in out["fem_model"]
    c = out["contacts"][0]
    # at rest the interface-heat FEM is the single body of λ_e + λ_r: it returns the parallel chain's T3
    assert c["fem"]["mean_dT"] == pytest.approx(c["winkler"]["mean_dT"], rel=5e-3)
    assert c["fem"]["heat_flow_elastomer"] == pytest.approx(0.25 * c["fem"]["heat_flow"], rel=1e-8)


def test_state_cli_table_and_a_warning_for_a_chain_without_numbers(state_files, capsys):
    # κ so small that the Péclet-aware re-solve is out of range: a warning line, the table without its numbers
    assert main(["state", str(state_files["paper"]), "--diffusivity", "1e-15", "--contacts", "hottest:1"]) == 0
    cap = capsys.readouterr()
    warn = cap.err.strip().splitlines()
    assert len(warn) == 1 and "warning: the peclet_aware chain reports no temperatures" in warn[0]
    lines = cap.out.strip().splitlines()
    assert lines[0].startswith("heat outside contacts") and "re-solve" in cap.out
    assert lines[-1].split()[-1] == "failed"  # the contact's match column
    assert main(["state", str(state_files["continuum"]), "--diffusivity", "1e-9", "--contacts", "hottest:1",
                 "--base-cells", "10"]) == 0
    row = capsys.readouterr().out.strip().splitlines()[-1].split()
    assert row[-1] in ("same", "changed") and float(row[-2]) > 1.0  # match and factor g


def exit_code(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse errors exit directly
        return exc.code


@pytest.mark.parametrize("argv_tail, message", [
    (["--diffusivity", "0"], "diffusivity"),
    (["--diffusivity", "-1e-7"], "diffusivity"),
    (["--diffusivity", "1e-7", "--contacts", "hottest:0"], "contacts"),
    (["--diffusivity", "1e-7", "--contacts", "coolest:2"], "contacts"),
])
def test_state_cli_bad_input_exits_2(state_files, capsys, argv_tail, message):
    assert exit_code(["state", str(state_files["paper"]), *argv_tail]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def _rewrite(src, dst, meta_change=None, **arrays_change):
    with np.load(src) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("meta")))
    meta.update(meta_change or {})
    arrays.update(arrays_change)
    np.savez(dst, meta=np.array(json.dumps(meta)), **arrays)
    return dst


def test_state_cli_bad_files_exit_2(tmp_path, state_files, capsys):
    def one_line(code, needle):
        assert code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], err

    src = state_files["paper"]
    one_line(main(["state", str(tmp_path / "missing.npz"), "--diffusivity", "1e-7"]), "not found")
    other = _rewrite(src, tmp_path / "old.npz", {"mdrflash_version": "0.0.1"})
    one_line(main(["state", str(other), "--diffusivity", "1e-7"]), "written by mdrflash 0.0.1")
    with np.load(src) as data:
        none = _rewrite(src, tmp_path / "none.npz", contact=np.zeros_like(data["contact"]))
    one_line(main(["state", str(none), "--diffusivity", "1e-7"]), "no contact")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    one_line(main(["state", str(junk), "--diffusivity", "1e-7"]), "junk.npz")
    fmt = _rewrite(src, tmp_path / "fmt.npz", {"format_version": 99})
    one_line(main(["state", str(fmt), "--diffusivity", "1e-7"]), "version")


def test_state_cli_other_version_exits_2_as_a_process(tmp_path, state_files):
    other = _rewrite(state_files["continuum"], tmp_path / "old.npz", {"mdrflash_version": "0.0.1"})
    p = run_module("fem_reference.cli", "state", str(other), "--diffusivity", "1e-9")
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.strip().splitlines()) == 1 and "0.0.1" in p.stderr


@pytest.mark.slow
def test_shape_aware_factor_gives_the_fem_mean_of_a_real_contact():
    # the Péclet-aware mean T3/g against the 3D FEM (its same-mesh Pe = 0 error removed)
    contact = C.chain_contacts(paper_state(0.7, n=1024)).hottest(1)[0]
    base = chain.contact_fem(contact, 0.0, MAT.lambda_star, method="3d")
    t3 = contact.winkler_disk()["mean_dT"]
    for pe in (0.3, 3.0):
        r = chain.contact_fem(contact, pe, MAT.lambda_star)
        fem = r.mean_temperature * t3 / base.mean_temperature
        g = C.peclet_conductance_factor(pe, profile=contact.heat)
        assert t3 / g == pytest.approx(fem, rel=0.01)  # measured <= 0.3 % (11 contacts)


def test_interface_heat_field_exports_both_bodies(tmp_path):
    import meshio

    from fem_reference import export

    r = solve.interface_heat(1.0, 3.0, C.StepProfile([0.0, 1.0], [2.0]), base_cells=12)
    m_ = meshio.read(export.write_vtu(r, tmp_path / "ih.vtu"))
    assert set(np.unique(m_.cell_data["body"][0])) == {1, 2}
    assert m_.point_data["temperature"].max() == pytest.approx(r.max_temperature, rel=1e-12)
