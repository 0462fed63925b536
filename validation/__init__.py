"""Validation of mdrflash against Heise (2015): one importable script per figure or check,
and the report that runs them all (:mod:`.report`, behind ``mdrflash report``).

This package builds on :mod:`mdrflash` (and :mod:`fem_reference`) and is never imported by
them. In a source checkout it is the top-level folder ``validation/`` (``python -m
validation.fig5_mean_temperature``); an installation puts it into site-packages as
``mdrflash_validation`` (a generic top-level name like ``validation`` would collide with
other distributions). The modules import each other relatively, so both names work.

Every script ``validation/<name>.py`` has

* ``run(quick=False, *, workdir=None, workers=None) -> dict``: the computation, no plotting.
  ``quick=True`` runs the same code path on fewer realisations and grid points; ``workdir``
  (optional) is where sweeps are checkpointed and cached (``<workdir>/<sweep>.nc``);
  ``workers`` is the process-pool size of the sweeps.
* ``plot(result, outdir) -> list of dict``: the figures of one result (PNG files with
  provenance metadata), each ``{"file": path, "caption": text}``.
* ``main()``: ``python -m validation.<name> [--quick] [--out DIR]`` runs, plots and prints
  the checks (``python -m validation.report --quick --out DIR`` writes the whole report).

The dict returned by ``run`` (the contract the report and the tests rely on):

``name, title, summary``
    Identifier, heading and a short markdown-free text (what is computed, how, and the known
    limitations met on the way).
``parameters``
    Everything needed to reproduce the numbers (JSON-ready).
``checks``
    List of ``{"name", "label", "value", "tolerance", "criterion", "passed", "detail",
    "digits", "headline", "source"}``; ``passed`` is a bool. A check states a property the
    model must have, with its tolerance.
``findings``
    Informative numbers (same keys minus ``tolerance``/``passed``), e.g. differences from the
    paper's approximate fits, failure fractions.
``tables``
    ``{key: {"caption", "columns", "rows"}}`` shown in the report and written as CSV.
``data``
    ``{key: xarray.Dataset}`` behind the figures, written as NetCDF.
``states``
    ``{key: dict}`` representative 1D chain states (arrays ``x, z, w, f, p, T, contact``),
    written as ``.vtu`` line meshes.
``fields``
    ``{key: fem_reference result}`` (FEM fields, written with ``fem_reference.export``).
``timings``
    Wall times [s].

:data:`SCRIPTS` lists the scripts in report order.
"""

SCRIPTS = (
    "fig4_friction_map",
    "fig5_mean_temperature",
    "fig6_flash_map",
    "fig7_cuts",
    "fig8_exponents",
    "check_full_contact",
    "check_power_models",
    "check_thermal_friction",
    "check_collapse",
    "check_discretisation",
    "check_coupling",
    "check_continuum",
    "check_fem_winkler",
    "check_fem_state",
    "check_subsurface_heat",
)
