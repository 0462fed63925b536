"""Power-law fits (Eq. 57): exact recovery, ranges, exclusions, honest bootstrap errors, and the
paper's Eq. 58 exponents."""

import numpy as np
import pytest
import xarray as xr

from mdrflash.errors import ParameterError
from mdrflash.fit import MASKS, fit_dataset, fit_power_law, paper_exponents

X = np.logspace(-2, 1, 16)


def noisy(b, seed, A=2.0, sigma=0.3, R=50, x=X):
    """``A x^b (1 + sigma ε)`` with independent standard normal ε per point and realisation."""
    rng = np.random.default_rng(seed)
    return A * x[:, None] ** b * (1.0 + sigma * rng.standard_normal((x.size, R)))


@pytest.mark.parametrize("b", [-0.7, 0.0, 0.4, 1.0, 1.6, 2.0])
def test_noise_free_power_law_is_recovered_exactly(b):
    y = 3.5 * X[:, None] ** b * np.ones((1, 8))
    f = fit_power_law(X, y, n_boot=200)
    assert f.exponent == pytest.approx(b, abs=1e-12)
    assert f.prefactor == pytest.approx(3.5, rel=1e-12)
    assert 0.0 <= f.exponent_err <= 1e-12
    assert f.ci_low == pytest.approx(b, abs=1e-12) and f.ci_high == pytest.approx(b, abs=1e-12)
    assert (f.n_points, f.n_excluded, f.n_realisations, f.n_boot) == (16, 0, 8, 200)
    assert f.rms_log_residual <= 1e-12


def test_range_selects_the_branch_of_a_broken_power_law():
    y = np.where(X < 1.0, X ** 2.0, X ** 0.5)[:, None] * np.ones((1, 4))
    low = fit_power_law(X, y, xmax=1.0)
    high = fit_power_law(X, y, xmin=1.0)
    assert low.exponent == pytest.approx(2.0, abs=1e-12)
    assert high.exponent == pytest.approx(0.5, abs=1e-12)
    assert low.xmax == pytest.approx(1.0, rel=1e-12) and high.xmin == pytest.approx(1.0, rel=1e-12)
    assert low.n_points + high.n_points == 16 + 1          # x = 1 is in both closed ranges
    whole = fit_power_law(X, y)
    assert 0.5 < whole.exponent < 2.0 and whole.rms_log_residual > 0.1


def test_range_bounds_match_rounded_grid_values():
    x = np.array([0.01, 0.1 * (1 + 1e-12), 1.0])
    f = fit_power_law(x, x[:, None] ** 1.5, xmax=0.1)
    assert f.n_points == 2


def test_nonfinite_and_nonpositive_means_are_excluded_and_counted():
    y = 2.0 * X[:, None] ** 1.2 * np.ones((1, 6))
    y[3, 2] = np.nan          # one missing realisation: the mean is undefined
    y[5] = -1.0               # non-positive mean
    y[7] = 0.0
    f = fit_power_law(X, y)
    assert (f.n_points, f.n_excluded) == (13, 3)
    assert f.exponent == pytest.approx(1.2, abs=1e-12)
    omit = fit_power_law(X, y, nan_policy="omit")
    assert (omit.n_points, omit.n_excluded) == (14, 2)
    assert omit.exponent == pytest.approx(1.2, abs=1e-12)


def test_fewer_than_two_points_gives_nan_not_a_number_made_up():
    y = X[:, None] ** 1.0 * np.ones((1, 3))
    f = fit_power_law(X, y, xmin=0.5, xmax=0.6)
    assert f.n_points == 0 and np.isnan(f.exponent) and np.isnan(f.exponent_err)
    g = fit_power_law(X, y, xmin=X[4], xmax=X[4])
    assert g.n_points == 1 and np.isnan(g.exponent)


def test_one_realisation_has_no_uncertainty():
    f = fit_power_law(X, X ** 1.3)
    assert f.exponent == pytest.approx(1.3, abs=1e-12)
    assert np.isnan(f.exponent_err) and f.n_realisations == 1


def test_realisation_axis_can_be_first():
    y = noisy(1.1, seed=3)
    a = fit_power_law(X, y, seed=5)
    b = fit_power_law(X, y.T, axis=0, seed=5)
    assert a == b


def test_same_seed_same_bootstrap():
    y = noisy(0.8, seed=4)
    assert fit_power_law(X, y, seed=9) == fit_power_law(X, y, seed=9)
    assert fit_power_law(X, y, seed=9).exponent_err != fit_power_law(X, y, seed=10).exponent_err


def test_resampling_keeps_realisations_paired_across_x():
    """Common random numbers: noise shared by all x of one realisation cancels in the slope,
    so the bootstrap error must be ~0 (resampling each x independently would not give 0)."""
    rng = np.random.default_rng(1)
    shared = 1.0 + 0.5 * rng.random(40)                       # one factor per realisation
    y = 2.0 * X[:, None] ** 1.4 * shared[None, :]
    f = fit_power_law(X, y)
    assert f.exponent == pytest.approx(1.4, abs=1e-12)
    assert f.exponent_err <= 1e-12


@pytest.mark.parametrize("b", [0.5, 1.6])
def test_exponent_within_three_sigma_and_errors_are_honest(b):
    """Over 50 noise seeds the recovered exponent lies within 3 bootstrap sigmas (allowing
    one miss of 50), and the spread of (b_fit - b)/err is ~1: errors neither too small nor
    too large."""
    z = []
    for seed in range(50):
        f = fit_power_law(X, noisy(b, seed), n_boot=400, seed=seed)
        z.append((f.exponent - b) / f.exponent_err)
    z = np.array(z)
    assert np.sum(np.abs(z) > 3.0) <= 1, z
    assert 0.75 <= np.std(z) <= 1.3, np.std(z)
    assert abs(np.mean(z)) <= 0.45                             # no bias (3σ of a mean of 50)


def test_confidence_interval_coverage_is_roughly_95_percent():
    b = 1.3
    hits = 0
    for seed in range(200):
        f = fit_power_law(X, noisy(b, 1000 + seed, sigma=0.2, R=40), n_boot=400, seed=seed)
        hits += f.ci_low <= b <= f.ci_high
    assert 0.85 <= hits / 200 <= 0.99, hits


@pytest.mark.parametrize("kwargs, message", [
    ({"x": X[:5]}, "points along x"),
    ({"xmin": 2.0, "xmax": 1.0}, "xmin <= xmax"),
    ({"x": np.linspace(-1.0, 1.0, 16)}, "> 0 in the fit range"),
    ({"n_boot": -1}, "n_boot"),
    ({"nan_policy": "drop"}, "nan_policy"),
])
def test_bad_arguments_raise(kwargs, message):
    args = {"x": X, "y": np.ones((16, 3))}
    args.update(kwargs)
    with pytest.raises(ParameterError, match=message):
        fit_power_law(args.pop("x"), args.pop("y"), **args)


def synthetic_dataset(seed=0, R=30):
    """A sweep-shaped dataset with dT_flash = A vbar^b(H) Fbar^0.4 (1 + noise)."""
    rng = np.random.default_rng(seed)
    hurst = np.array([-0.5, 0.5, 2.0])
    vbar = np.logspace(-2, 1, 8)
    Fbar = np.array([0.5, 5.0])
    b = paper_exponents(hurst)["beta_T"]
    y = (0.1 * vbar[None, :, None, None] ** b[:, None, None, None]
         * Fbar[None, None, :, None] ** 0.4
         * (1 + 0.1 * rng.standard_normal((3, 8, 2, R))))
    conv = np.ones(y.shape, dtype=bool)
    status = np.zeros(y.shape, dtype=np.int8)
    dims = ("hurst", "vbar", "Fbar", "realisation")
    ds = xr.Dataset({"dT_flash": (dims, y, {"units": "K"}), "converged": (dims, conv),
                     "status": (dims, status)},
                    coords={"hurst": hurst, "vbar": vbar, "Fbar": Fbar,
                            "realisation": np.arange(R)})
    return ds, b


def test_fit_dataset_recovers_exponents_per_hurst():
    ds, b = synthetic_dataset()
    res = fit_dataset(ds, "dT_flash", "vbar", at={"Fbar": 0.5}, n_boot=300)
    assert res["exponent"].dims == ("hurst",)
    z = (res["exponent"].values - b) / res["exponent_err"].values
    assert np.all(np.abs(z) < 4), z
    assert np.all(res["n_points"].values == 8)
    both = fit_dataset(ds, "dT_flash", "Fbar", n_boot=100)
    assert both["exponent"].dims == ("hurst", "vbar")
    np.testing.assert_allclose(both["exponent"].values, 0.4, atol=0.1)
    assert res.attrs["variable"] == "dT_flash" and "provenance" in res.attrs


@pytest.mark.parametrize("mask, expected_points", [("failed", 7), ("nonconverged", 6),
                                                   ("none", 8)])
def test_fit_dataset_masks(mask, expected_points):
    """A failed solve (status 3) removes its point unless mask='none'; a force-jump solve
    (status 1, converged False) is kept by the default mask."""
    ds, _ = synthetic_dataset()
    ds["converged"][0, 2, 0, 4] = False
    ds["status"][0, 2, 0, 4] = 3
    ds["converged"][0, 5, 0, 1] = False
    ds["status"][0, 5, 0, 1] = 1
    res = fit_dataset(ds, "dT_flash", "vbar", at={"Fbar": 0.5}, mask=mask, n_boot=50)
    assert int(res["n_points"][0]) == expected_points
    assert int(res["n_excluded"][0]) == 8 - expected_points
    assert int(res["n_points"][1]) == 8
    assert mask in MASKS


def test_fit_dataset_rejects_bad_requests():
    ds, _ = synthetic_dataset()
    with pytest.raises(ParameterError, match="no variable"):
        fit_dataset(ds, "mu", "vbar")
    with pytest.raises(ParameterError, match="not on the grid"):
        fit_dataset(ds, "dT_flash", "vbar", at={"Fbar": 1.0})
    with pytest.raises(ParameterError, match="no such dimension"):
        fit_dataset(ds, "dT_flash", "vbar", at={"Lambda": 1.0})
    with pytest.raises(ParameterError, match="mask"):
        fit_dataset(ds, "dT_flash", "vbar", mask="some")


def test_mean_temperature_in_full_contact_goes_as_vbar_squared():
    """End to end: a real sweep in full contact (huge Fbar, small vbar, viscosity fixed at η0,
    temperatures evaluated with λ*) has ΔT_mean ∝ v0² exactly (Eq. 55)."""
    from mdrflash.sweep import SweepConfig, run_sweep
    c = SweepConfig(hurst=(1.0, 2.0), vbar=(0.001, 0.002, 0.004), Fbar=(4000.0,), n=256,
                    dx=2e-6, rms_height=1e-6, realisations=4, seed=2, shear_modulus=1e6,
                    viscosity=1e4, lambda_star=1e-6, isothermal=True)
    ds = run_sweep(c, progress=False)
    assert np.all(ds["contact_fraction"].values == 1.0)
    res = fit_dataset(ds, "dT_mean", "vbar", n_boot=50)
    np.testing.assert_allclose(res["exponent"].values, 2.0, atol=1e-8)


# Eq. 58 as restated in docs/model/fits.md (piecewise linear in H)
@pytest.mark.parametrize("H, expected", [
    (-0.5, (1.6, 0.4, 1.0, 0.8)),
    (0.5, (1.69 - 0.32, 0.32 + 0.13, 0.87 - 0.42, 0.8 - 0.15)),
    (1.5, (1.0, 0.32 + 0.39, 0.0, 0.5)),
    (2.5, (1.0, 0.84, 0.0, 0.5)),
])
def test_paper_exponents(H, expected):
    got = paper_exponents(H)
    for key, value in zip(("beta_T", "alpha_T", "beta_N", "alpha_N"), expected):
        assert got[key] == pytest.approx(value, abs=1e-12), key
    vec = paper_exponents(np.array([H, H]))
    assert vec["alpha_T"].shape == (2,)
    assert vec["alpha_T"][1] == pytest.approx(got["alpha_T"], abs=0)


def test_paper_exponents_are_continuous_where_the_paper_is():
    eps = 1e-9
    for key, H in [("alpha_T", 2.0), ("alpha_N", 0.0), ("alpha_N", 1.0)]:
        assert paper_exponents(H - eps)[key] == pytest.approx(paper_exponents(H + eps)[key],
                                                              abs=0.01), (key, H)
    # the printed formulas jump elsewhere; they are kept as printed
    for key, H, jump in [("beta_T", 0.0, 0.09), ("alpha_T", 0.0, -0.08), ("beta_N", 0.0, -0.13),
                         ("beta_T", 1.0, -0.05), ("beta_N", 1.0, -0.03)]:
        step = paper_exponents(H + eps)[key] - paper_exponents(H - eps)[key]
        assert step == pytest.approx(jump, abs=1e-6), (key, H)
    with pytest.raises(ParameterError):
        paper_exponents(3.5)
