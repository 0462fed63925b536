"""VTU files round-trip through meshio with the named fields; figures carry content and provenance."""

import json

import meshio
import numpy as np
import pytest

from fem_reference import crosscheck as C
from fem_reference import export as E
from fem_reference import solve as S


@pytest.fixture(scope="module")
def results():
    return {
        "axisymmetric": S.disk("flux", base_cells=12),
        "3d": S.disk("isothermal", peclet=1.0, base_cells=8),
        "two-body": S.two_body(1.0, 4.0, base_cells=12),
    }


@pytest.mark.parametrize("kind", ["axisymmetric", "3d", "two-body"])
def test_vtu_round_trip(results, kind, tmp_path):
    r = results[kind]
    path = E.write_vtu(r, tmp_path / f"{kind}.vtu")
    m = meshio.read(path)
    assert set(m.point_data) >= {"temperature", "heat_flux"}
    assert set(m.cell_data) >= {"heat_flux", "body"}
    np.testing.assert_allclose(m.points, r.points.T, rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(m.point_data["temperature"], r.temperature_field, rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(m.cell_data["heat_flux"][0], r.heat_flux_field.T, rtol=1e-14, atol=1e-300)
    assert m.point_data["heat_flux"].shape == (r.mesh.nvertices, 3)
    assert m.cells[0].data.shape == (r.mesh.nelements, r.mesh.t.shape[0])
    side = json.loads((tmp_path / f"{kind}.vtu.json").read_text())
    assert {"version", "git_commit", "parameters"} <= set(side)
    assert side["parameters"]["heat_flow"] == pytest.approx(r.heat_flow, rel=1e-12)


def test_nodal_heat_flux_is_exact_for_a_linear_field(results):
    # a linear temperature has one gradient everywhere; the size-weighted average must reproduce it
    r = results["3d"]
    fake = type("R", (), {})()
    fake.mesh = r.mesh
    fake.heat_flux_field = np.tile(np.array([[1.0], [-2.0], [0.5]]), (1, r.mesh.nelements))
    np.testing.assert_allclose(E.nodal_heat_flux(fake), np.tile([[1.0], [-2.0], [0.5]], (1, r.mesh.nvertices)), rtol=1e-12)


def test_mirrored_vtu_doubles_the_domain(results, tmp_path):
    r = results["3d"]
    m = meshio.read(E.write_vtu(r, tmp_path / "full.vtu", mirror=True))
    assert m.points.shape[0] == 2 * r.mesh.nvertices
    n = r.mesh.nvertices
    np.testing.assert_allclose(m.points[n:, 1], -m.points[:n, 1], rtol=1e-14, atol=0)
    np.testing.assert_allclose(m.point_data["heat_flux"][n:, 1], -m.point_data["heat_flux"][:n, 1], rtol=1e-14, atol=1e-300)


def test_write_vtu_rejects_other_suffixes(results, tmp_path):
    with pytest.raises(ValueError, match="vtu"):
        E.write_vtu(results["3d"], tmp_path / "x.vtk")


def _luminance(png_path):
    import matplotlib.image as mpimg

    img = mpimg.imread(png_path)[..., :3]
    return img @ np.array([0.299, 0.587, 0.114]), img.shape


@pytest.mark.parametrize("kind", ["axisymmetric", "3d"])
def test_surface_png_shows_a_hot_contact_on_a_cool_surface(results, kind, tmp_path):
    path = E.surface_png(results[kind], tmp_path / f"{kind}.png", window=3.0, size=(400, 340))
    lum, shape = _luminance(path)
    assert shape[:2] == (340, 400)
    h, w = lum.shape
    centre = lum[h // 2 - 5 : h // 2 + 5, w // 2 - 5 : w // 2 + 5].mean()
    # a point well outside the contact, inside the plotted square (lower-left quadrant)
    outside = lum[int(0.72 * h) : int(0.74 * h), int(0.3 * w) : int(0.32 * w)].mean()
    assert centre > outside + 0.3  # inferno: hot = bright
    assert json.loads((tmp_path / f"{kind}.png.json").read_text())["git_commit"]


def test_crosscheck_plot_and_table(tmp_path):
    table = C.winkler_crosscheck(peclets=(0.0, 0.01, 0.1, 1.0), base_cells=8, locate=False)
    assert [row["peclet"] for row in table] == [0.0, 0.01, 0.1, 1.0]
    assert table[0]["conductance_ratio_corrected"] == pytest.approx(1.0, rel=1e-15)
    assert 0.01 < table.limits["1%"] < 0.1
    path = E.plot_crosscheck(table, tmp_path / "cc.png")
    lum, shape = _luminance(path)
    assert shape[0] > 300 and lum.std() > 0.05
    side = json.loads((tmp_path / "cc.png.json").read_text())
    assert side["limits"]["1%"] == pytest.approx(table.limits["1%"], rel=1e-12)
    assert {"version", "git_commit", "seconds"} <= set(side)
