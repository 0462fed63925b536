"""The FEM on the contacts a chain state has (PHYSICS.md §9): exact radial loads, the Pe = 0 MDR
check on real contacts, the moving disk against the exact mean, heat generated at the interface
(the parallel partition), and the ``fem-reference state`` command."""

import json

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
    return C.provisional_state(z, DX, MAT, **{"vbar": 1.0, "Fbar": 5.0, "isothermal": False, **kw})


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


@pytest.mark.parametrize("hurst", [0.0, 0.7, 2.0])
@pytest.mark.parametrize("power", ["paper", "dissipated"])
def test_fem_fed_with_chain_contact_heat_returns_t3_at_rest(hurst, power):
    # PHYSICS.md §9: the FEM heated by the MDR flux q3 of a real contact returns the Winkler
    # temperatures mapped by T3 (mean and maximum), to its mesh error
    heat = C.chain_contacts(paper_state(hurst, power=power))
    for contact in heat.hottest(3):
        r = chain.contact_fem(contact, 0.0, MAT.lambda_star)
        w = contact.winkler_disk()
        assert r.method == "axisymmetric"
        assert r.heat_flow == pytest.approx(contact.heat_flow, rel=1e-11)
        assert r.mean_temperature == pytest.approx(w["mean_dT"], rel=5e-3)  # measured <= 0.23 % (52 contacts)
        # the maximum sits on a cusp of T3 (a step edge of the piecewise-constant heat), where P1
        # converges slowly: measured <= 2.6 % over 52 contacts on the default aligned mesh, 1.1 %
        # with base_cells=56 (the 0.5 % is not met for the maximum; see README_fem.md)
        assert r.max_temperature == pytest.approx(w["max_dT"], rel=3e-2)


@pytest.mark.slow
def test_maximum_at_a_cusp_converges_with_the_mesh():
    sp = C.StepProfile([0.0, 0.6, 1.0], [1.0, 0.0])  # T3 = 1/2 on r <= 0.6 (λ = 1), cusp at 0.6
    errs = []
    for base in (40, 80, 120):
        r = solve.disk("radial-flux", radial_flux=sp, base_cells=base, align_grading=12, mu_first=1 / 4096)
        d = r.disk_nodes
        at = np.argmin(np.abs(r.mesh.p[0, d] - 0.6))
        errs.append(abs(r.temperature_field[d][at] - 0.5))
    assert errs[2] < errs[1] < errs[0]
    assert errs[-1] < 2e-3  # 0.4 % of the cusp value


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


@pytest.fixture(scope="module")
def state_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("state") / "state.npz"
    chain.save_provisional_state(paper_state(0.7, n=256), path)
    return path


def test_state_crosscheck_keys_and_pe0_agreement(state_file):
    st = chain.load_state(state_file)
    out = chain.state_crosscheck(st, 1e300, contacts="hottest:2")  # κ -> ∞: Pe -> 0
    assert {"contacts", "heat_outside_contacts_fraction", "version", "git_commit", "parameters"} <= set(out)
    assert len(out["contacts"]) == 2
    for c in out["contacts"]:
        assert {"peclet", "half_width", "heat_flow", "centre", "fem", "winkler", "peclet_aware"} <= set(c)
        assert c["peclet"] < 1e-200
        assert c["fem"]["mean_dT"] == pytest.approx(c["winkler"]["mean_dT"], rel=5e-3)
        assert c["peclet_aware"]["mean_dT"] == pytest.approx(c["winkler"]["mean_dT"], rel=1e-12)  # g(0) = 1
    assert out["contacts"][0]["chain_max_dT"] >= out["contacts"][1]["chain_max_dT"]  # hottest first
    assert 0.0 <= out["heat_outside_contacts_fraction"] < 1.0


def test_state_cli_json_and_vtu(state_file, tmp_path, capsys):
    code = main(["state", str(state_file), "--diffusivity", "1e-3", "--contacts", "hottest:1", "--json",
                 "--vtu", str(tmp_path)])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    c = d["contacts"][0]
    assert c["peclet"] > 0 and c["fem"]["method"] == "3d"
    assert c["fem"]["mean_dT"] < c["winkler"]["mean_dT"]  # the moving body removes more heat
    corr = c["fem_corrected"]
    assert corr["mean_dT"] == pytest.approx(c["fem"]["mean_dT"] / (1 + corr["rest_mean_error"]), rel=1e-12)
    assert abs(corr["rest_mean_error"]) < 1e-2
    assert (tmp_path / "contact_0.vtu").stat().st_size > 1000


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
def test_state_cli_bad_input_exits_2(state_file, capsys, argv_tail, message):
    assert exit_code(["state", str(state_file), *argv_tail]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_state_cli_bad_files_exit_2(tmp_path, state_file, capsys):
    assert main(["state", str(tmp_path / "missing.npz"), "--diffusivity", "1e-7"]) == 2
    assert "not found" in capsys.readouterr().err
    # another version
    with np.load(state_file) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays.pop("meta")))
    meta["version"] = "0.0.1"
    other = tmp_path / "old.npz"
    np.savez(other, meta=np.array(json.dumps(meta)), **arrays)
    assert main(["state", str(other), "--diffusivity", "1e-7"]) == 2
    assert "written by mdrflash '0.0.1'" in capsys.readouterr().err
    # no contacts
    arrays["contact"] = np.zeros_like(arrays["contact"])
    meta["version"] = m.__version__
    none = tmp_path / "none.npz"
    np.savez(none, meta=np.array(json.dumps(meta)), **arrays)
    assert main(["state", str(none), "--diffusivity", "1e-7"]) == 2
    assert "no contact" in capsys.readouterr().err
    # not a state file
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    assert main(["state", str(junk), "--diffusivity", "1e-7"]) == 2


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
