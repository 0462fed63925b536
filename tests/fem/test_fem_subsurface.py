"""Heat released below the contact (fem_reference.subsurface): a volumetric source in the
elastomer under a conducting counter body, against the interface flux (depth → 0), the
exact loads and energy balance, the insulated and the perfectly conducting limits, the exact
two-limit identity, the analytic axis temperature of the insulated case, and the mesh."""

import json
import math

import numpy as np
import pytest

from fem_reference import export, forms, solve
from fem_reference import subsurface as S

UNIFORM = forms.PolynomialRadialFlux([1.0 / np.pi])  # Q = 1 W on the unit disk
#: the parallel law for a uniform (not isothermal) flux at rest: mean = 32/(3 pi^2) Q/(4a(l1+l2))
UNIFORM_MEAN_FACTOR = 32.0 / (3.0 * np.pi**2)
#: measured refine-0 errors of the source mean are 0.12-1.0 % (module docstring); bound for tests
MESH_TOL = 1.2e-2


# --------------------------------------------------------------------------- depth -> 0


@pytest.mark.parametrize("l2", [1.0, 10.0])
def test_depth_zero_is_interface_heat_with_a_uniform_flux(l2):
    r = S.subsurface_heat(1.0, l2, 0.0)
    ih = solve.interface_heat(1.0, l2, UNIFORM)
    assert r.heat_flow == pytest.approx(1.0, rel=1e-13)
    assert r.mean_interface_temperature == pytest.approx(ih.mean_temperature, rel=1e-10)
    assert r.max_interface_temperature == pytest.approx(ih.max_temperature, rel=1e-10)
    assert r.heat_flow_2 == pytest.approx(ih.heat_flow_2, rel=1e-10)
    # the parallel law at rest (uniform flux: its mean factor), to the mesh error (measured 1.2e-3)
    assert r.ratio_parallel == pytest.approx(UNIFORM_MEAN_FACTOR, rel=3e-3)
    assert r.heat_fraction_2 == pytest.approx(l2 / (1.0 + l2), rel=1e-9)  # exact split
    # at depth 0 the source mean is the interface's (heat-weighted = area mean for a uniform flux)
    assert r.source_mean_temperature == pytest.approx(r.mean_interface_temperature, rel=1e-10)


@pytest.mark.parametrize("shape", S.SHAPES)
def test_thin_layer_tends_to_the_interface_flux(shape):
    r0 = S.subsurface_heat(1.0, 10.0, 0.0, shape=shape)
    prev = None
    for d in (1e-3, 1e-4, 1e-5):
        r = S.subsurface_heat(1.0, 10.0, d, shape=shape)
        dev = abs(r.source_mean_temperature / r0.source_mean_temperature - 1.0)
        assert dev < 3.0 * d  # O(depth): measured 1.0 d (uniform) to 2.1 d (isothermal)
        assert r.mean_interface_temperature == pytest.approx(r0.mean_interface_temperature, rel=d)
        if prev is not None:
            assert dev < 0.25 * prev  # linear in depth (measured 0.11-0.21 per decade)
        prev = dev


def test_isothermal_shape_at_depth_zero_is_the_parallel_law():
    iso = solve.interface_heat(1.0, 3.0, S._IsothermalFlux())
    r = S.subsurface_heat(1.0, 3.0, 0.0, shape="isothermal")
    assert r.mean_interface_temperature == pytest.approx(iso.mean_temperature, rel=1e-10)
    assert r.ratio_parallel == pytest.approx(1.0, abs=3e-3)  # isothermal interface (mesh error 2.5e-3)
    assert r.max_interface_temperature == pytest.approx(r.mean_interface_temperature, rel=3e-3)


# --------------------------------------------------------------------------- loads, energy


@pytest.mark.parametrize("shape", S.SHAPES)
@pytest.mark.parametrize("depth", [0.013, 0.25, 1.0, 2.0])
def test_source_loads_are_exact_in_total(shape, depth):
    from fem_reference import mesh as M
    m = M.meridian_mesh(24, 40.0)
    F = S.source_loads(m.mesh.p, m.mesh.t, depth, shape)
    assert 2.0 * np.pi * F.sum() == pytest.approx(1.0, rel=1e-13)
    # first moments, exact too: int sigma z dV = -depth/2; uniform: int sigma r^2 dV = 1/2
    z = m.mesh.p[1]
    assert 2.0 * np.pi * np.dot(F, z) == pytest.approx(-0.5 * depth, rel=1e-12)
    if shape == "uniform":
        # r^2 is not P1, but its interpolant's error integrates to O(h^2): loose
        assert 2.0 * np.pi * np.dot(F, m.mesh.p[0] ** 2) == pytest.approx(0.5, rel=1e-2)
    assert np.all(F >= -1e-15)  # hat functions and density are non-negative


@pytest.mark.parametrize("l2", [0.0, 0.5, 10.0, math.inf])
def test_energy_balance(l2):
    r = S.subsurface_heat(2.0, l2, 0.7, power=3.0)
    assert r.heat_flow == pytest.approx(3.0, rel=1e-13)
    assert r.heat_flow_1 + r.heat_flow_2 == pytest.approx(r.heat_flow, rel=1e-10)
    assert r.heat_flow_1 > 0
    if l2 == 0.0:
        assert abs(r.heat_flow_2) < 1e-10
    else:
        assert 0.0 < r.heat_flow_2 < r.heat_flow


def test_physical_units_scale():
    base = S.subsurface_heat(1.0, 4.0, 0.5)
    r = S.subsurface_heat(0.2, 0.8, 1e-6, radius=2e-6, power=5e-3)
    scale = 5e-3 / (2e-6 * 0.2)  # T ~ Q/(a lambda)
    assert r.source_mean_temperature == pytest.approx(base.source_mean_temperature * scale, rel=1e-10)
    assert r.max_temperature == pytest.approx(base.max_temperature * scale, rel=1e-10)
    assert r.heat_flow_2 / r.heat_flow == pytest.approx(base.heat_fraction_2, rel=1e-10)
    for key in ("ratio_parallel", "ratio_series", "ratio_single"):
        assert getattr(r, key) == pytest.approx(getattr(base, key), rel=1e-10)
    assert r.max_temperature_position[1] == pytest.approx(base.max_temperature_position[1] * 2e-6, abs=1e-18)


# --------------------------------------------------------------------------- the limits of the counter body


def test_tiny_counter_body_is_the_single_body():
    one = S.subsurface_heat(1.0, 0.0, 1.0)
    two = S.subsurface_heat(1.0, 1e-9, 1.0)
    assert one.method == "single-body" and two.method == "two-body"
    assert two.source_mean_temperature == pytest.approx(one.source_mean_temperature, rel=1e-8)
    assert two.max_temperature == pytest.approx(one.max_temperature, rel=1e-8)
    assert two.heat_fraction_2 == pytest.approx(0.0, abs=1e-8)
    n1 = one.mesh.nvertices  # the two-body mesh keeps body 1's nodes first, in the same order
    np.testing.assert_allclose(two.temperature_field[:n1], one.temperature_field, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("depth", [0.25, 1.0, 2.0])
def test_insulated_counter_body_against_the_exact_axis_temperature(depth):
    r = S.subsurface_heat(1.0, 0.0, depth)
    p = r.mesh.p
    axis = np.nonzero((p[0] == 0.0) & (p[1] >= -4.0))[0]
    exact = S.insulated_uniform_axis_temperature(p[1, axis], depth)
    err = np.max(np.abs(r.temperature_field[axis] - exact)) / exact.max()
    assert err < 3e-3  # measured 1.3e-3 to 2.4e-3 at refine 0, order 2
    # its maximum is the exact one at the surface centre (nodal max: within the mesh error)
    assert r.max_temperature == pytest.approx(float(exact.max()), rel=3e-3)


def test_insulated_axis_temperature_limits():
    # depth -> 0: the uniform-flux disk's centre q a / lambda
    t0 = S.insulated_uniform_axis_temperature(0.0, 1e-7, radius=2.0, conductivity=0.5, power=3.0)
    assert t0 == pytest.approx(3.0 / (np.pi * 4.0) * 2.0 / 0.5, rel=1e-6)
    # far below a short source: a point source of 2Q in the full space (image), 2Q/(4 pi lambda |z|)
    t = S.insulated_uniform_axis_temperature(-200.0, 0.01)
    assert t == pytest.approx(2.0 / (4.0 * np.pi * 200.0), rel=1e-4)


def test_perfectly_conducting_counter_body():
    r = S.subsurface_heat(1.0, math.inf, 1.0)
    assert r.method == "dirichlet"
    assert r.mean_interface_temperature == 0.0 and r.max_interface_temperature == 0.0
    assert r.source_mean_temperature > 0.0 and r.max_temperature > 0.0
    assert r.max_temperature_position[1] < 0.0  # the hottest point is inside the rubber
    assert r.dT_parallel == 0.0 and r.ratio_parallel == math.inf
    assert r.dT_series == pytest.approx(r.dT_single) and r.ratio_series == pytest.approx(r.ratio_single)
    d = r.as_dict()
    assert d["ratio_parallel"] == math.inf
    json.dumps(d)  # serialisable (inf as Infinity)
    r0 = S.subsurface_heat(1.0, math.inf, 0.0)  # the source on the wall: no rise at all
    assert r0.source_mean_temperature == 0.0 and math.isnan(r0.ratio_parallel)
    assert r0.heat_fraction_2 == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("shape", S.SHAPES)
def test_every_counter_body_is_the_mixture_of_the_two_limits(shape):
    ins = S.subsurface_heat(1.0, 0.0, 0.6, shape=shape)
    wall = S.subsurface_heat(1.0, math.inf, 0.6, shape=shape)
    n1 = ins.mesh.nvertices
    for l2 in (0.3, 1.0, 10.0):
        r = S.subsurface_heat(1.0, l2, 0.6, shape=shape)
        mix = S.partition_mixture(1.0, l2, ins.temperature_field, wall.temperature_field)
        np.testing.assert_allclose(r.temperature_field[:n1], mix, rtol=1e-10, atol=1e-13)
        assert r.source_mean_temperature == pytest.approx(
            S.partition_mixture(1.0, l2, ins.source_mean_temperature, wall.source_mean_temperature), rel=1e-10)
        assert r.heat_flow_2 == pytest.approx(l2 / (1.0 + l2) * wall.heat_flow_2, rel=1e-10)
        # ratio to the parallel law = c_ins + (l2/l1) c_wall
        assert r.ratio_parallel == pytest.approx(ins.ratio_single + l2 * wall.ratio_single, rel=1e-10)


def test_temperatures_fall_as_the_counter_body_conducts_better():
    for d in (0.25, 1.0):
        t = [S.subsurface_heat(1.0, l2, d).source_mean_temperature for l2 in (0.0, 1.0, 10.0, math.inf)]
        assert all(a > b for a, b in zip(t, t[1:]))


# --------------------------------------------------------------------------- against the laws


def test_ratio_to_the_parallel_law_grows_with_depth_for_a_conducting_counter_body():
    depths = (0.0, 0.25, 0.5, 1.0, 2.0)
    rp = [S.subsurface_heat(1.0, 10.0, d).ratio_parallel for d in depths]
    assert all(b > a for a, b in zip(rp, rp[1:])), rp
    assert rp[0] == pytest.approx(UNIFORM_MEAN_FACTOR, rel=3e-3)
    assert rp[3] == pytest.approx(2.53, rel=0.01)  # depth = a (validation table, refine 3: 2.528)
    # and it stays far below the series law's temperature
    rs = [S.subsurface_heat(1.0, 10.0, d).ratio_series for d in depths]
    assert max(rs) < 0.25


def test_equal_conductivities_parallel_law_overestimates_deep_sources():
    r = S.subsurface_heat(1.0, 1.0, 1.0)
    assert 0.80 < r.ratio_parallel < 0.88  # 0.842 (validation table)
    assert r.ratio_series == pytest.approx(r.ratio_parallel / 4.0, rel=1e-12)  # lambda* = (l1 + l2)/4 here


# --------------------------------------------------------------------------- mesh


@pytest.mark.parametrize("l2,depth", [(10.0, 1.0), (math.inf, 0.25), (1.0, 2.0)])
def test_mesh_convergence(l2, depth):
    c = S.subsurface_convergence(1.0, l2, depth, levels=(0, 1, 2))
    s = c["source_mean_temperature"]
    # refine 0 -> 1 changes the source mean by less than 0.5 % (measured 1.0e-3 to 3.8e-3) ...
    assert s["relative_change"][0] < 5e-3
    # ... and it converges: the next change is about half (order ~2 in the cell size, h/sqrt2 per level)
    assert 0.35 < s["relative_change"][1] / s["relative_change"][0] < 0.65
    assert 1.5 < s["observed_order"] < 2.5
    assert s["relative_error"][0] < MESH_TOL
    assert np.all(np.diff(s["values"]) > 0)  # from below
    assert c["cells"] == [40, 57, 80]


def test_domain_size():
    a = S.subsurface_heat(1.0, 10.0, 2.0, outer_radius=40.0)
    b = S.subsurface_heat(1.0, 10.0, 2.0, outer_radius=80.0)
    assert b.source_mean_temperature == pytest.approx(a.source_mean_temperature, rel=2e-4)  # measured 6.6e-5


# --------------------------------------------------------------------------- input, output


@pytest.mark.parametrize("kwargs,match", [
    ({"lambda1": 0.0}, "lambda1"),
    ({"lambda1": math.inf}, "lambda1"),
    ({"lambda2": -1.0}, "lambda2"),
    ({"lambda2": math.nan}, "lambda2"),
    ({"lambda2": "x"}, "lambda2"),
    ({"depth": -0.1}, "depth"),
    ({"depth": math.nan}, "depth"),
    ({"depth": 6.0}, "depth"),
    ({"depth": 1.0, "outer_radius": 4.0}, "depth"),
    ({"radius": 0.0}, "radius"),
    ({"shape": "gaussian"}, "shape"),
    ({"refine": -1}, "refine"),
    ({"refine": 1.5}, "refine"),
    ({"base_cells": 2}, "base_cells"),
    ({"outer_radius": 2.0}, "outer_radius"),
    ({"solver": "cg"}, "solver"),
    ({"power": 0.0}, "power"),
])
def test_bad_input_names_the_parameter(kwargs, match):
    args = {"lambda1": 1.0, "lambda2": 1.0, "depth": 0.5, **kwargs}
    with pytest.raises(ValueError, match=match):
        S.subsurface_heat(**args)


def test_depth_is_in_metres():
    r = S.subsurface_heat(1.0, 1.0, 3e-6, radius=1e-6)  # 3 a: allowed
    assert r.depth == 3e-6
    with pytest.raises(ValueError, match="depth"):
        S.subsurface_heat(1.0, 1.0, 6e-6, radius=1e-6)


def test_convergence_levels_are_checked():
    with pytest.raises(ValueError, match="levels"):
        S.subsurface_convergence(1.0, 1.0, 0.5, levels=(0, 2))


def test_result_dict_and_field_export(tmp_path):
    import meshio

    r = S.subsurface_heat(1.0, 3.0, 0.5, base_cells=12)
    d = r.as_dict()
    for key in ("mean_interface_temperature", "source_mean_temperature", "max_temperature", "heat_flow_1",
                "heat_flow_2", "ratio_parallel", "ratio_series", "ratio_single", "dT_parallel", "dT_series"):
        assert key in d and math.isfinite(d[key])
    assert d["dT_parallel"] == pytest.approx(1.0 / 16.0) and d["dT_series"] == pytest.approx(1.0 / 3.0)
    json.dumps(d)
    m_ = meshio.read(export.write_vtu(r, tmp_path / "sub.vtu"))
    assert set(np.unique(m_.cell_data["body"][0])) == {1, 2}
    assert m_.point_data["temperature"].max() == pytest.approx(r.max_temperature, rel=1e-12)
