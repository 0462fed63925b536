"""The paper's set-up and the grids of its figures (Heise 2015, Section 3 and Figs. 4-8), defined
once; the sweep examples, the validation report, the benchmarks and the tests use these.

Set-up (Section 3; :doc:`/model/fits`): ``N`` = 5000 sites of ``DX`` = 2 µm, RMS height
``RMS_HEIGHT`` = 1 µm, shear modulus ``SHEAR_MODULUS`` G = 1 MPa, viscosity ``VISCOSITY``
η0 = 1e4 Pa s (τ0 = η0/G = 10 ms), ``T0`` = 300 K, ``ACTIVATION`` Ũ = 8.67 (a 30 K rise
halves η); 200 realisations per point. The effective conductivity ``LAMBDA_STAR`` λ* =
1e-6 W/(m K) and the master ``SEED`` are this project's choices: Λ = G h²/(λ* τ0 T0) ≈ 0.33
gives flash temperatures ΔT_flash/T0 of a few % at v̄ = 10, the scale of the paper's Fig. 6.

Grids: the maps (Figs. 4, 6) are ``MAP_HURST`` = 0.7 over v̄ in ``VBAR_RANGE`` × F̄ in
``FBAR_RANGE`` (log-spaced, ``N_GRID`` values each); the cuts (Figs. 7, 8) run ``N_HURST``
values of H over ``HURST_RANGE`` against v̄ at F̄ = ``FBAR_CUT`` and against F̄ at v̄ =
``VBAR_CUT``. The ranges are this project's reading (the paper's printed ranges are
garbled); the cuts' fixed values are the paper's. ``QUICK_MAP`` and ``QUICK_CUTS`` are the
smaller variants of the quick validation report (same code path).

Schemes: every sweep here takes ``scheme`` (``"paper"``, the reproduction and the default, or
``"continuum"``, :doc:`/model/continuum`; a tuple makes it an axis). The report runs one sweep per
scheme; :func:`scheme_name` gives the continuum's sweeps their own names (``map`` and
``map_continuum``), so the paper scheme's sweeps keep their names and configurations.

Grids of the report's newer sections: ``COUPLING_LAMBDA`` (the thermal couplings Λ of the
exponents-vs-coupling study, with the isothermal solve as the Λ → 0 limit) and the
refinement study's ``DISCRETISATION_*``.

Nothing here imports the rest of the package at import time (:mod:`mdrflash.material` takes
its defaults ``T0`` and ``ACTIVATION`` from here).
"""

#: G [Pa]
SHEAR_MODULUS = 1e6
#: η0 [Pa s] at T0
VISCOSITY = 1e4
#: site spacing dx [m]
DX = 2e-6
#: RMS height h [m]
RMS_HEIGHT = 1e-6
#: number of sites per profile
N = 5000
#: reference temperature [K]
T0 = 300.0
#: Ũ = U0/(k_B T0) (dimensionless)
ACTIVATION = 8.67
#: effective thermal conductivity λ* [W/(m K)]
LAMBDA_STAR = 1e-6
#: master seed of the realisations
SEED = 1
#: realisations per point
REALISATIONS = 200

#: H of the maps (Figs. 4, 6)
MAP_HURST = 0.7
#: v̄ and F̄ ranges of the maps and cuts (dimensionless)
VBAR_RANGE = (0.01, 10.0)
FBAR_RANGE = (0.5, 50.0)
#: H range of the cuts (the paper's whole range, Eq. 3)
HURST_RANGE = (-1.0, 3.0)
#: v̄ of the force cut (Fig. 7 left) and F̄ of the velocity cut (Fig. 7 right)
VBAR_CUT = 0.1
FBAR_CUT = 0.5
#: values per v̄/F̄ axis, and H values of the cuts, in the full set
N_GRID = 16
N_HURST = 9
#: the quick report's variants (fewer points and realisations, same code path)
QUICK_MAP = {"n_grid": 6, "realisations": 16}
QUICK_CUTS = {"hurst": (-1.0, 0.0, 0.5, 1.0, 2.0, 3.0), "n_grid": 6, "realisations": 12}
#: discretisation schemes of :func:`mdrflash.slide`, the reproduction first
SCHEMES = ("paper", "continuum")
#: thermal couplings Λ = G h²/(λ* τ0 T0) of the exponents-vs-coupling study besides the
#: paper set's (1/3); Λ → 0 is the isothermal solve (temperatures ∝ Λ, exponents exact)
COUPLING_LAMBDA = (1.0 / 30.0, 1.0, 10.0 / 3.0)
#: realisations per point of the coupling study's sweeps at Λ other than the paper set's
#: (full report; the paper set's Λ reuses the 200-realisation cuts)
COUPLING_REALISATIONS = 50
#: the quick report's coupling study: H values (rough and smooth ends of QUICK_CUTS)
QUICK_COUPLING_HURST = (-1.0, 0.0, 2.0, 3.0)
#: the refinement study: H, v̄, F̄, refinement factors r (the profile resampled linearly at
#: dx/r, same v0, G, η0, F_N, λ*) and realisations (full, quick)
DISCRETISATION_HURST = (-0.5, 0.7, 2.0)
DISCRETISATION_VBAR = {False: (0.01, 0.0316227766017, 0.1, 0.316227766017, 1.0, 3.16227766017,
                               10.0), True: (0.01, 0.1, 1.0, 10.0)}
DISCRETISATION_FBAR = {False: (0.5, 1.58113883008, 5.0, 15.8113883008, 50.0),
                       True: (0.5, 5.0, 50.0)}
DISCRETISATION_REFINEMENT = (1, 2, 4, 8)
DISCRETISATION_REALISATIONS = {False: 8, True: 1}


def vbar_grid(num=N_GRID):
    """``num`` log-spaced v̄ over :data:`VBAR_RANGE` (exact ends, 12 significant digits)."""
    from .sweep.config import log_grid
    return log_grid(*VBAR_RANGE, num)


def Fbar_grid(num=N_GRID):
    """``num`` log-spaced F̄ over :data:`FBAR_RANGE`."""
    from .sweep.config import log_grid
    return log_grid(*FBAR_RANGE, num)


def hurst_grid(num=N_HURST):
    """``num`` equally spaced H over :data:`HURST_RANGE`."""
    from .sweep.config import lin_grid
    return lin_grid(*HURST_RANGE, num)


def material(lambda_star=LAMBDA_STAR, **changes):
    """The paper's :class:`mdrflash.Material` with ``lambda_star`` [W/(m K)] (None:
    isothermal only); ``changes`` replace ``shear_modulus``, ``viscosity``, ``T0`` or
    ``activation``."""
    from .material import Material
    p = {"shear_modulus": SHEAR_MODULUS, "viscosity": VISCOSITY, "T0": T0,
         "activation": ACTIVATION}
    p.update(changes)
    return Material(p["shear_modulus"], p["viscosity"], lambda_star=lambda_star, T0=p["T0"],
                    activation=p["activation"])


def stiffness():
    """Site stiffness ``k = 4 G dx`` [N/m] of the paper's set-up (ν = 1/2)."""
    return material().stiffness(DX)


def profiles(hurst, realisations, n=N, seed=SEED):
    """The realisations ``0..realisations-1`` exactly as a sweep draws them, shape (R, n) [m]."""
    from .surface import self_affine_profiles
    return self_affine_profiles(n, DX, RMS_HEIGHT, hurst, realisations, seed)


def scheme_name(name, scheme):
    """The sweep name for ``scheme``: ``name`` for the paper scheme (the reproduction keeps its
    names), ``f"{name}_continuum"`` for the continuum scheme, ``name`` for a scheme axis."""
    if isinstance(scheme, str) and scheme != "paper":
        return f"{name}_{scheme}"
    return name


def lambda_star_for(Lambda):
    """λ* [W/(m K)] of the thermal coupling ``Lambda`` = G h²/(λ* τ0 T0) on the paper's set-up."""
    return SHEAR_MODULUS * RMS_HEIGHT ** 2 / (Lambda * (VISCOSITY / SHEAR_MODULUS) * T0)


def sweep_config(name, hurst, vbar, Fbar, realisations=REALISATIONS, *, lambda_star=LAMBDA_STAR,
                 isothermal=False, power="paper", n=N, seed=SEED, scheme="paper"):
    """A :class:`mdrflash.sweep.SweepConfig` on the paper's set-up.

    Parameters
    ----------
    name : str
        Sweep name.
    hurst, vbar, Fbar : sequence of float
        Axes (H, v̄ = v0 τ0/dx, F̄ = F_N/(k h)).
    realisations : int
        Profiles per point.
    lambda_star : float
        λ* [W/(m K)].
    isothermal : bool
        Viscosity fixed at η0 (temperatures still evaluated).
    power : {"paper", "dissipated"}
        Site power model.
    n : int
        Sites per profile.
    seed : int
        Master seed.
    scheme : str or tuple of str
        Discretisation (``"paper"`` or ``"continuum"``; a tuple: an axis). ``name`` is used
        as given.
    """
    from .sweep.config import SweepConfig
    return SweepConfig(name=name, hurst=tuple(hurst), vbar=tuple(vbar), Fbar=tuple(Fbar),
                       n=n, dx=DX, rms_height=RMS_HEIGHT, realisations=realisations, seed=seed,
                       shear_modulus=SHEAR_MODULUS, viscosity=VISCOSITY,
                       lambda_star=lambda_star, T0=T0, activation=ACTIVATION, power=power,
                       isothermal=bool(isothermal), scheme=scheme)


def map_sweep(n_grid=N_GRID, realisations=REALISATIONS, *, name="map", scheme="paper", **kw):
    """The map of Figs. 4 and 6: H = :data:`MAP_HURST`, ``n_grid`` v̄ × ``n_grid`` F̄
    (``kw``: the keywords of :func:`sweep_config`); named :func:`scheme_name` ``(name,
    scheme)``."""
    return sweep_config(scheme_name(name, scheme), (MAP_HURST,), vbar_grid(n_grid),
                        Fbar_grid(n_grid), realisations, scheme=scheme, **kw)


def cut_sweeps(hurst=None, n_grid=N_GRID, realisations=REALISATIONS, *, suffix="",
               scheme="paper", **kw):
    """The cuts of Figs. 7 and 8: ``vbar_cut`` (every H × ``n_grid`` v̄ at F̄ =
    :data:`FBAR_CUT`) and ``Fbar_cut`` (every H × ``n_grid`` F̄ at v̄ = :data:`VBAR_CUT`);
    ``hurst`` defaults to :func:`hurst_grid`. Named :func:`scheme_name` of ``"vbar_cut" +
    suffix`` (and ``"Fbar_cut" + suffix``) and ``scheme``."""
    H = hurst_grid() if hurst is None else tuple(hurst)
    return (sweep_config(scheme_name("vbar_cut" + suffix, scheme), H, vbar_grid(n_grid),
                         (FBAR_CUT,), realisations, scheme=scheme, **kw),
            sweep_config(scheme_name("Fbar_cut" + suffix, scheme), H, (VBAR_CUT,),
                         Fbar_grid(n_grid), realisations, scheme=scheme, **kw))


def paper_sweeps(realisations=REALISATIONS, n=N, *, seed=SEED, lambda_star=LAMBDA_STAR,
                 n_grid=N_GRID, n_hurst=N_HURST, scheme="paper"):
    """The paper's full set (Figs. 4-8) as three sweeps: ``map``, ``vbar_cut``, ``Fbar_cut``.

    Thermal, paper power model; with the defaults 544 points × 200 realisations (the same
    set as ``examples/paper_full.toml``).

    Parameters
    ----------
    realisations : int
        Profiles per point.
    n : int
        Sites per profile.
    seed : int
        Master seed.
    lambda_star : float
        λ* [W/(m K)].
    n_grid, n_hurst : int
        Grid sizes (16 and 9 in the paper set).
    scheme : str
        Discretisation (:func:`scheme_name` names the sweeps).

    Returns
    -------
    list of SweepConfig
    """
    kw = dict(n=n, seed=seed, lambda_star=lambda_star, scheme=scheme)
    return [map_sweep(n_grid, realisations, **kw),
            *cut_sweeps(hurst_grid(n_hurst), n_grid, realisations, **kw)]


def quick_sweeps(scheme="paper"):
    """The quick report's variants of :func:`paper_sweeps` (:data:`QUICK_MAP`,
    :data:`QUICK_CUTS`)."""
    return [map_sweep(**QUICK_MAP, scheme=scheme), *cut_sweeps(**QUICK_CUTS, scheme=scheme)]
