"""FEM against the exact Pe = 0 results for all four problems, with observed convergence orders.

Two kinds of tolerance: "the solver converged" (residuals, invariants exact
in the discrete problem, ~1e-9) and "the model agrees with theory" (the
discretisation error at the default mesh, ~3e-3, stated per case).
"""

import numpy as np
import pytest

from fem_reference import analytic as A
from fem_reference import crosscheck as C
from fem_reference import solve as S

# (bc, tolerance at the default mesh, interval of the observed order in h = (pi/2)/cells)
PROBLEMS = [
    ("isothermal", 3e-3, (1.7, 2.1)),
    ("flux", 1.5e-3, (1.8, 2.2)),
    ("profile", 6e-3, (1.5, 2.0)),
    ("two-body", 3e-3, (1.7, 2.1)),
]


@pytest.mark.parametrize("bc, tol, _order", PROBLEMS)
def test_default_mesh_matches_exact_value(bc, tol, _order):
    if bc == "two-body":
        r = S.two_body(1.0, 3.0)
        value, exact = r.conductance_ratio, 1.0  # Q / (4 a lambda* dT)
    elif bc == "flux":
        r = S.disk("flux")
        value, exact = r.mean_temperature, A.uniform_flux_mean_temperature(0.0)
    elif bc == "profile":
        r = S.disk("profile")
        value, exact = r.heat_flow, A.mdr_heat_flow(A.parabolic_profile)
    else:
        r = S.disk("isothermal")
        value, exact = r.heat_flow, A.isothermal_disk_heat_flow(1.0, 1.0, 1.0)
    assert r.method == "axisymmetric"
    assert r.residual < 1e-9
    assert value == pytest.approx(exact, rel=tol)


@pytest.mark.parametrize("bc, _tol, order_range", PROBLEMS)
def test_observed_order_of_convergence(bc, _tol, order_range):
    study = C.convergence_study(bc, 0.0, refines=(0, 1, 2, 3), base_cells=16)
    lo, hi = order_range
    assert lo <= study["order"] <= hi
    errors = np.abs([row["error"] for row in study["rows"]])
    assert np.all(np.diff(errors) < 0)
    # Richardson extrapolation with the observed order removes most of the error
    assert abs(study["extrapolated"] - study["exact"]) < 0.1 * errors[-1]


def test_flux_centre_temperature_converges_to_qa_over_lambda():
    h, e = [], []
    for k in range(4):
        r = S.disk("flux", refine=k, base_cells=16)
        h.append(0.5 * np.pi / r.cells)
        e.append(r.max_temperature - A.uniform_flux_centre_temperature())
    assert np.polyfit(np.log(h), np.log(np.abs(e)), 1)[0] == pytest.approx(2.25, abs=0.35)
    assert abs(e[-1]) < 3e-4


def test_isothermal_field_matches_weber_solution():
    r = S.disk("isothermal", refine=2)
    p = r.mesh.p
    err = np.abs(r.temperature_field - A.isothermal_disk_temperature(p[0], p[1]))
    rim = np.hypot(p[0] - 1.0, p[1])
    assert err.max() < 5e-3  # nodes next to the rim, where T ~ 1 - c sqrt(distance)
    assert err[rim > 0.05].max() < 1e-3
    # the flux density of the elements under the disk follows (1 - r^2)^(-1/2) away from the rim
    qz = -r.heat_flux_field[2]
    cent = p[:, r.mesh.t].mean(axis=1)
    below = (cent[1] > -0.02) & (cent[0] < 0.7)
    np.testing.assert_allclose(qz[below], A.isothermal_disk_flux_density(cent[0, below]), rtol=0.03)


def test_flux_surface_profile_matches_elliptic_closed_form():
    r = S.disk("flux", refine=2)
    d = r.disk_nodes
    exact = A.uniform_flux_surface_temperature(r.mesh.p[0, d], 0.0, 0.0)
    assert np.max(np.abs(r.temperature_field[d] - exact)) < 2e-3


def test_second_profile_heat_flow_matches_mdr_rule():
    prof = lambda s: (1 - s**2) ** 2  # noqa: E731
    r = S.disk("profile", profile=prof, refine=2)
    assert r.heat_flow == pytest.approx(A.mdr_heat_flow(prof), rel=4e-3)


@pytest.mark.parametrize("l1, l2", [(1.0, 1.0), (1.0, 3.0), (0.05, 5.0)])
def test_two_body_interface_is_isothermal_at_the_weighted_temperature(l1, l2):
    r = S.two_body(l1, l2, temperature_difference=2.0)
    assert r.interface_spread < 1e-9 * 2.0  # found by the solver, not imposed
    assert r.interface_temperature == pytest.approx((l1 - l2) / (l1 + l2) * 1.0, abs=1e-9)
    assert r.conductance_ratio == pytest.approx(1.0, rel=3e-3)
    swapped = S.two_body(l2, l1, temperature_difference=2.0)
    assert swapped.heat_flow == pytest.approx(r.heat_flow, rel=1e-9)


def test_physical_scaling_of_the_disk_problem():
    base = S.disk("isothermal")
    r = S.disk("isothermal", radius=2e-6, conductivity=0.3, temperature=-5.0)
    assert r.heat_flow == pytest.approx(base.heat_flow * 2e-6 * 0.3 * -5.0, rel=1e-10)
    assert r.conductance_ratio == pytest.approx(base.conductance_ratio, rel=1e-10)
    f = S.disk("flux", radius=3.0, conductivity=0.5, flux=2.0)
    assert f.heat_flow == pytest.approx(2.0 * np.pi * 9.0, rel=1e-12)  # q pi a^2
    assert f.mean_temperature_scaled == pytest.approx(S.disk("flux").mean_temperature, rel=1e-10)


def test_far_field_truncation_error_is_small_and_decays():
    study = C.domain_size_study("isothermal", 0.0, outer_radii=(5.0, 10.0, 20.0, 40.0), refine=2, base_cells=40)
    ch = np.abs([row["change"] for row in study["rows"][:-1]])
    assert np.all(np.diff(ch) < 0)
    assert ch[0] < 1e-4  # R = 5 a
    assert ch[1] < 2e-5  # R = 10 a


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"peclet": -0.1}, "peclet"),
        ({"peclet": float("nan")}, "peclet"),
        ({"peclet": 150.0}, "peclet"),
        ({"refine": -1}, "refine"),
        ({"refine": 2.5}, "refine"),
        ({"refine": 9}, "refine"),
        ({"radius": 0.0}, "radius"),
        ({"conductivity": -1.0}, "conductivity"),
        ({"temperature": 0.0}, "temperature"),
        ({"bc": "robin"}, "bc"),
        ({"outer_radius": 2.0}, "outer_radius"),
        ({"method": "axisymmetric", "peclet": 1.0}, "axisymmetric"),
        ({"base_cells": 2}, "base_cells"),
        ({"profile": 3.0, "bc": "profile"}, "profile"),
        ({"solver": "cg"}, "solver"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        S.disk(**kwargs)


@pytest.mark.parametrize("kwargs, name", [({"lambda1": 0.0, "lambda2": 1.0}, "lambda1"), ({"lambda1": 1.0, "lambda2": np.inf}, "lambda2")])
def test_two_body_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=name):
        S.two_body(**kwargs)


def test_failed_solve_raises_instead_of_returning_numbers(monkeypatch):
    monkeypatch.setattr(S, "RESIDUAL_TOL", 1e-30)  # unattainable: the check must fire
    with pytest.raises(S.SolverError, match="residual"):
        S.disk("isothermal", base_cells=8)
