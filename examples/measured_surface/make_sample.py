"""Write the example's sample files (synthetic stand-ins for measurements).

* ``sample_map.x3p`` — a 160 x 160 height map, pixel 2 µm, ISO 25178-72 (x3p) format,
  written with SurfaceTopography in single precision (104 KB). It is a non-periodic window,
  with a tilt, cut out of a periodic 512 x 512 isotropic self-affine map (Hurst exponent
  0.7, RMS height 3 µm before cutting), as an instrument sees a piece of a larger surface.
* ``sample_scan.txt`` — a profilometer-style x-y trace (two columns, x and height in µm,
  500 points at 2 µm) along another part of the same surface, with a tilt.
* ``sample_provenance.json`` — how they were made (version, commit, parameters).

No real measurement ships with the project; these files exercise the same reading path.
Run ``python examples/measured_surface/make_sample.py`` to re-create them (same heights;
the x3p container records its own creation date).
"""

import os
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PARAMS = dict(n_big=512, pixel=2e-6, hurst=0.7, rms_height=3e-6, seed=20150101,
              map_window=(100, 260, 200, 360), map_tilt=(2e-3, -1e-3),
              scan_row=400, scan_cols=(0, 500), scan_tilt=1.5e-3)


def isotropic_map(n, pixel, hurst, rms_height, rng):
    """Periodic n x n Gaussian random map [m], 2-D spectrum ∝ |q|^-2(H+1) for
    0 < |q| <= π/pixel."""
    qx = 2 * np.pi * np.fft.fftfreq(n, pixel)
    q = np.hypot(qx[:, None], qx[None, :])
    c2 = np.zeros_like(q)
    band = (q > 0) & (q <= np.pi / pixel)
    c2[band] = q[band] ** (-2 * (hurst + 1))
    h = np.fft.ifft2(np.fft.fft2(rng.standard_normal((n, n))) * np.sqrt(c2)).real
    return h * (rms_height / h.std())


def main():
    import SurfaceTopography as st
    from mdrflash.io import write_json
    from mdrflash.provenance import provenance

    t0 = time.perf_counter()
    p = PARAMS
    big = isotropic_map(p["n_big"], p["pixel"], p["hurst"], p["rms_height"],
                        np.random.default_rng(p["seed"]))
    i0, i1, j0, j1 = p["map_window"]
    cut = big[i0:i1, j0:j1]
    x = np.arange(cut.shape[0]) * p["pixel"]
    y = np.arange(cut.shape[1]) * p["pixel"]
    cut = cut + p["map_tilt"][0] * x[:, None] + p["map_tilt"][1] * y[None, :]
    topo = st.Topography(cut, (cut.shape[0] * p["pixel"], cut.shape[1] * p["pixel"]),
                         unit="m", periodic=False)
    topo.to_x3p(os.path.join(HERE, "sample_map.x3p"), dtype="F",
                manufacturer="mdrflash example (synthetic)", model="make_sample.py")
    c0, c1 = p["scan_cols"]
    line = big[p["scan_row"], c0:c1]
    xs = np.arange(len(line)) * p["pixel"]
    line = line + p["scan_tilt"] * xs
    np.savetxt(os.path.join(HERE, "sample_scan.txt"), np.c_[xs * 1e6, line * 1e6], fmt="%.4f %.6f",
               header="synthetic profilometer trace (mdrflash examples/measured_surface)\n"
                      "x [um]   height [um]")
    prov = provenance(p, {"seconds": time.perf_counter() - t0})
    write_json(os.path.join(HERE, "sample_provenance.json"), prov)
    print("wrote sample_map.x3p, sample_scan.txt, sample_provenance.json in", HERE)


if __name__ == "__main__":
    main()
