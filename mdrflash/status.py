"""Outcome of a solve: one integer code, carried unchanged from the kernels to every output.

:class:`Status` is an :class:`enum.IntEnum`. The compiled kernels return its values as plain
ints (``kernels.ST_*`` are ``int(Status.*)``), :class:`mdrflash.SlideResult` holds the
:class:`Status` (``status_message`` says it in words, with the site it concerns), a sweep
stores the integer in its NetCDF variable ``status`` (``flag_values``/``flag_meanings`` list
the codes), and the fits and the validation report read it back as integers.

Which solves count: :func:`usable` is the one rule the fits (:mod:`mdrflash.fit`), the
report and its figures (``validation/``) apply. A target force inside a force jump or a
thermal force jump (:doc:`/model/chain`, :doc:`/model/temperature`) has no state that meets it exactly; the solver returns
the nearest self-consistent state, flagged, with its force residual. (The continuum scheme
follows its folds to the target, :doc:`/model/continuum`; it flags a thermal force jump
only where that search fails.) Such a state is a real
steady state at a slightly different force and stands in for the target when it is within
:data:`USABLE_FORCE_RTOL` of it.
"""

import enum
import math


class Status(enum.IntEnum):
    """Outcome of one solve (the integer is what every output stores)."""

    #: a sweep's solve raised an arithmetic error (never returned by the solver itself)
    EXCEPTION = -2
    #: every tolerance met
    CONVERGED = 0
    #: the target normal force lies inside a force jump; the jump's state is returned
    FORCE_JUMP = 1
    #: the iteration limit was reached before the force tolerance
    ITERATION_LIMIT = 2
    #: a site has no self-consistent contact state (its status flips with its temperature)
    INCONSISTENT_CONTACT = 3
    #: no positive self-consistent temperature exists
    NO_TEMPERATURE = 4
    #: the target lies inside a thermal force jump; the nearest self-consistent state is
    #: returned
    THERMAL_FORCE_JUMP = 5
    #: the state meets the target force on a branch where the force falls with the
    #: indentation (``dF_N/dz0 < 0``): the unstable middle branch of a fold under force
    #: control; returned, flagged, not counted as converged
    UNSTABLE_BRANCH = 6

    @property
    def label(self):
        """Lower-case name, e.g. ``"force_jump"`` (the NetCDF ``flag_meanings`` word)."""
        return self.name.lower()

    @property
    def failed(self):
        """True for the outcomes without a state (the solver returns NaN observables)."""
        return self in (Status.EXCEPTION, Status.ITERATION_LIMIT, Status.INCONSISTENT_CONTACT,
                        Status.NO_TEMPERATURE)

    def describe(self, site=-1):
        """The outcome in words; ``site`` (>= 0) names the site it concerns."""
        text = _MESSAGES[self]
        if site is not None and site >= 0 and self in _WITH_SITE:
            text += f" (site {site})"
        return text


_MESSAGES = {
    Status.EXCEPTION: "the solver raised an arithmetic error for this realisation",
    Status.CONVERGED: "converged",
    Status.FORCE_JUMP: "target normal force lies inside a force jump (a site starting to touch "
                       "behind a contact); the jump's indentation is returned with its residual",
    Status.ITERATION_LIMIT: "iteration limit reached before the force tolerance",
    Status.INCONSISTENT_CONTACT: "a site has no self-consistent contact state (its contact "
                                 "status flips with its own temperature)",
    Status.NO_TEMPERATURE: "no positive self-consistent temperature exists (a thermal "
                           "runaway: some part would be hotter than the viscosity law's "
                           "admissible range)",
    Status.THERMAL_FORCE_JUMP: "target normal force lies inside a thermal force jump: between "
                               "the returned state and the next one a site's self-consistent "
                               "temperature changes discontinuously (paper scheme: a grazing "
                               "site has no self-consistent contact state, its status flips "
                               "with its own temperature; continuum scheme: a fold of a site's "
                               "equation at strong heating that the fold search could not "
                               "follow to the target); the nearest self-consistent state is "
                               "returned with its residual",
    Status.UNSTABLE_BRANCH: "the state meets the target force where the normal force falls "
                            "with the indentation (dF_N/dz0 < 0): the unstable middle branch of "
                            "a fold under force control; it is not a state a force-controlled "
                            "contact would stay in",
}
_WITH_SITE = (Status.INCONSISTENT_CONTACT, Status.NO_TEMPERATURE, Status.THERMAL_FORCE_JUMP)

#: the flagged outcomes that still carry a steady state (at a force off the target)
FORCE_JUMPS = (Status.FORCE_JUMP, Status.THERMAL_FORCE_JUMP)
#: a flagged jump state stands in for the target within this relative force residual
#: (isothermal jumps stay below ~1 % at n = 5000; thermal ones at strong heating can be
#: off by a factor of ten)
USABLE_FORCE_RTOL = 0.05


def is_jump(status):
    """True where ``status`` is a force jump or a thermal force jump (elementwise)."""
    return (status == Status.FORCE_JUMP) | (status == Status.THERMAL_FORCE_JUMP)


def usable(status, force_residual):
    """Whether a solve counts: converged, or a flagged (thermal) force-jump state whose
    force is within :data:`USABLE_FORCE_RTOL` of the target.

    Parameters
    ----------
    status : int, Status, ndarray or xarray.DataArray
        Status code(s).
    force_residual : float, ndarray or xarray.DataArray
        ``(Σ f - F_N)/F_N`` (dimensionless); None or NaN (displacement control, failed
        solve) never qualifies a jump state.

    Returns
    -------
    bool or boolean array of the inputs' shape
    """
    if force_residual is None:
        force_residual = math.nan
    near = abs(force_residual) <= USABLE_FORCE_RTOL
    return (status == Status.CONVERGED) | (is_jump(status) & near)
