"""Sweeps over realisations × parameters, batched through any executor, checkpointed to disk.

A sweep is the Cartesian product of parameter axes (``hurst × vbar × Fbar`` and optionally
``Lambda``, ``activation``, ``power``, ``n``, ``dx``, ``rms_height``) times ``realisations``
rough profiles per point. Every solve is the thermal (or isothermal) steady state of
:func:`mdrflash.slide` with ``strict=False``: a solve that fails is recorded with
``converged = False``, its status and NaN observables, never dropped.

One job per module, in the order of the computation:

* :mod:`.config` — :class:`SweepConfig` (the declarative key table), the TOML layout
  (:func:`load_sweeps`), the grids;
* :mod:`.task` — the unit of work: :func:`solve_chunk` (one point × a block of
  realisations), :func:`run_point`, :func:`material_for`, the stored :data:`VARIABLES`;
* :mod:`.checkpoint` — one file per finished task, resume after an interrupt;
* :mod:`.executors` — serial, process pool, any ``concurrent.futures`` executor, Dask;
  interrupts;
* :mod:`.dataset` — the xarray Dataset, NetCDF writing and reading (:func:`open_results`,
  :func:`result_groups`);
* :mod:`.runner` — :func:`run_sweep` and :func:`run_sweeps`, which put these together.

Conventions
-----------
* **Seeds.** Realisation ``r`` of every point is drawn from
  :func:`mdrflash.surface.realisation_rng` ``(seed, r)``: the phases of realisation ``r``
  are the same at every ``hurst``, ``vbar``, ``Fbar``, ... (common random numbers), so the
  curves of one realisation over an axis are smooth and differences between points are not
  blurred by profile-to-profile noise.
* **Dimensionless thermal coupling** (:doc:`/model/groups`): ``Λ = G h²/(λ* τ0 T0)``; a sweep that
  gives ``Lambda`` sets ``λ* = G h²/(Λ τ0 T0)`` per point.
* Temperatures are stored in kelvin (``dT_mean``, ``dT_flash``); divide by the dataset
  attribute ``T0`` for ``ΔT/T0``. ``status`` holds :class:`mdrflash.status.Status` codes.

The paper's full set is :func:`mdrflash.paper.paper_sweeps` (``examples/paper_full.toml``).
"""

from .config import (EXTRA_AXES, MAIN_AXES, SCHEMA_VERSION, SweepConfig, lin_grid, load_sweeps,
                     log_grid, sweeps_from_dict)
from .dataset import RUN_ATTRS, open_results, result_groups, status_counts, strip_run_attrs
from .runner import run_sweep, run_sweeps
from .task import VARIABLES, material_for, run_point, solve_chunk

__all__ = ["EXTRA_AXES", "MAIN_AXES", "RUN_ATTRS", "SCHEMA_VERSION", "SweepConfig",
           "VARIABLES", "lin_grid", "load_sweeps", "log_grid", "material_for", "open_results",
           "result_groups", "run_point", "run_sweep", "run_sweeps", "solve_chunk",
           "status_counts", "strip_run_attrs", "sweeps_from_dict"]
