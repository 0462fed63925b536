"""3D finite-element reference for the half-space heat problem behind mdrflash (:doc:`/model/half-space-heat`).

The 1D model's thermal step assumes every Winkler element conducts
``2 lambda* dx``, so that a contact of radius ``a`` conducts ``4 a lambda*``
(Eqs. 37-41), valid while the Peclet number is small (Eq. 34). This package
checks the claim with field solutions of Eq. 32 in the half-space.

Conventions
-----------
* Body ``z < 0`` (and ``z > 0`` for the second body of the two-body problem);
  contact disk ``r < a`` on ``z = 0``; surface insulated outside the disk;
  temperature rises vanish far away.
* Contact frame: the material streams at ``v = (v0, 0, 0)``, i.e. along +x,
  so the thermal wake trails towards +x. ``kappa Laplace(T) = v0 dT/dx``.
* Peclet number ``Pe = v0 a / (2 kappa)``; ``Pe = 0`` is pure conduction.
* Winkler reference: ``sum 2 lambda* dx Delta T`` over the chord of length
  ``2a`` is ``4 a lambda* Delta T``, so ``conductance_ratio = Q / (4 a lambda T_mean)``.

Layout: :mod:`.mesh` -> :mod:`.forms` -> :mod:`.solve` -> :mod:`.analytic`
-> :mod:`.export`; :mod:`.crosscheck` holds the Winkler cross-check, the
convergence and domain-size studies and the isothermal-disk conductance table,
:mod:`.chain` the FEM on the contacts of a chain state (:doc:`/model/heat-3d`),
:mod:`.cli` the ``fem-reference`` command.
"""

from fem_reference.provenance import package_version

__version__ = package_version()

__all__ = ["__version__", "disk", "two_body", "interface_heat", "winkler_crosscheck", "state_crosscheck",
           "load_state", "write_vtu", "surface_png"]


def __getattr__(name):  # lazy re-exports: importing the package stays cheap
    if name in ("disk", "two_body", "interface_heat"):
        from fem_reference import solve

        return getattr(solve, name)
    if name in ("state_crosscheck", "load_state"):
        from fem_reference import chain

        return getattr(chain, name)
    if name == "winkler_crosscheck":
        from fem_reference.crosscheck import winkler_crosscheck

        return winkler_crosscheck
    if name in ("write_vtu", "surface_png"):
        from fem_reference import export

        return getattr(export, name)
    raise AttributeError(f"module 'fem_reference' has no attribute {name!r}")
