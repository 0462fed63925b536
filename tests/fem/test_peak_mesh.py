"""3D meshes graded towards the circle of a moving contact's peak (fem_reference.chain.peak_fem):
the FEM maximum converges to the semi-analytic peak of mdrflash.conduction.moving_disk_peak."""

import numpy as np
import pytest

from fem_reference import chain, solve
from mdrflash import conduction as C


class _Contact:
    """The two attributes of a chain contact that the FEM needs."""

    def __init__(self, heat):
        self.heat = heat
        self.half_width = heat.radius
        self.full_ring = False


def test_graded_3d_maximum_converges_to_the_semi_analytic_peak():
    # heat peaked inside the contact: the moving maximum sits on the cusp at the inner step edge
    ct = _Contact(C.StepProfile([0.0, 0.4, 1.0], [1.0, 0.35]))
    pe, lam = 3.0, 1.0
    peak, pos = C.moving_disk_peak(ct.heat, pe, lam, return_position=True)
    assert np.hypot(*pos) == pytest.approx(0.4, abs=1e-9)
    errs = []
    for cells in (8, 12):
        r, radius = chain.peak_fem(ct, pe, lam, base_cells=cells, n_phi=cells)
        assert radius == pytest.approx(0.4, abs=1e-9)
        errs.append(r.max_temperature / peak - 1)
        # the mean is unaffected by the grading: the exact Fourier form of the disk mean
        assert r.mean_temperature == pytest.approx(ct.heat.moving_disk_mean(pe, lam), rel=1.5e-2)
    # the FEM's nodal maximum on a cusp lies below the field's and closes in as the mesh refines
    assert errs[0] < errs[1] < 0 and abs(errs[1]) < 0.06
    ungraded = chain.contact_fem(ct, pe, lam, base_cells=12, n_phi=12).max_temperature / peak - 1
    assert ungraded < errs[1]


def test_peak_grading_is_validated_in_3d():
    with pytest.raises(ValueError, match="peak"):
        solve.disk("flux", peclet=1.0, method="3d", peak=1.5, base_cells=6)
