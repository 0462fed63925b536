"""Worked example: from a measured-format file to a flash temperature.

1. The map ``sample_map.x3p`` (x3p, read by SurfaceTopography; units from the file) becomes
   the 1-D MDR substitute profile (``mdrflash.mdr_substitute_profile``), one realisation per
   phase draw, and each realisation slides with the temperature-dependent viscosity.
2. The profilometer trace ``sample_scan.txt`` (plain x-y text in µm) is read as a line scan
   (``mdrflash.read_profile``: detrended, closed by its end-to-end tilt) and slides the same
   way.

Paper set-up (Heise 2015, Sec. 3): G = 1 MPa, η0 = 1e4 Pa s, λ* = 1e-6 W/(m K),
T0 = 300 K, Ũ = 8.67; dx = 2 µm (the map's pixel).

Usage: ``python examples/measured_surface/run.py [--quick] [--out results.json]``.
"""

import argparse
import os
import time

import numpy as np

import mdrflash as m

HERE = os.path.dirname(os.path.abspath(__file__))
MAP = os.path.join(HERE, "sample_map.x3p")
SCAN = os.path.join(HERE, "sample_scan.txt")

MATERIAL = dict(shear_modulus=1e6, viscosity=1e4, lambda_star=1e-6, T0=300.0)
DX = 2e-6            # site spacing [m]
N = 640              # sites of the substitute chain (4 x the map's side)
VBAR = 0.1           # v0 tau0 / dx  -> v0 = 2e-5 m/s
FBAR = 5.0          # F_N / (k h), h the map's RMS height -> F_N in newtons below


def run(quick=False, seed=1):
    """Slide over the substitute of the map (``realisations`` phase draws) and over the line
    scan; returns a dict of inputs, surface statistics and flash temperatures."""
    t0 = time.perf_counter()
    mat = m.Material(**MATERIAL)
    realisations = 2 if quick else 16
    velocity = VBAR * DX / mat.relaxation_time                     # [m/s]
    first = m.mdr_substitute_profile(MAP, n=N, dx=DX, seed=seed, realisation=0)
    normal_force = FBAR * mat.stiffness(DX) * first.info["map_rms_height"]   # [N]
    rows = []
    for r in range(realisations):
        p = first if r == 0 else m.mdr_substitute_profile(MAP, n=N, dx=DX, seed=seed,
                                                          realisation=r)
        res = m.slide(p.heights, p.dx, mat, velocity=velocity, normal_force=normal_force,
                      isothermal=False)
        rows.append(dict(realisation=r, mu=res.mu, contact_fraction=res.contact_fraction,
                         dT_mean=res.dT_mean, dT_flash=res.dT_flash, iterations=res.iterations,
                         residual=res.residual, converged=res.converged))
    scan = m.read_profile(SCAN, unit="um")
    res = m.slide(scan.heights, scan.dx, mat, velocity=velocity, normal_force=normal_force,
                  isothermal=False)
    flash = np.array([row["dT_flash"] for row in rows])
    info = first.info
    keep = ("map_shape", "map_pixel", "unit", "window", "window_restored", "map_rms_height",
            "map_rms_gradient", "band", "variance_fraction", "gradient2_fraction", "rms_height",
            "rms_slope_spectral", "rms_slope")
    return {
        "inputs": dict(material=MATERIAL, dx=DX, n=N, vbar=VBAR, Fbar=FBAR, velocity=velocity,
                       normal_force=normal_force, seed=seed, realisations=realisations,
                       map=os.path.basename(MAP), scan=os.path.basename(SCAN)),
        "substitute": {k: info[k] for k in keep},
        "per_realisation": rows,
        "flash_over_T0_mean": float(flash.mean() / mat.T0),
        "flash_over_T0_sem": float(flash.std(ddof=1) / np.sqrt(len(flash)) / mat.T0),
        "line_scan": dict(n=scan.n, rms_height=scan.info["rms_height"],
                          rms_slope=scan.info["rms_slope"],
                          rms_slope_change=scan.info["rms_slope_change"], mu=res.mu,
                          contact_fraction=res.contact_fraction, dT_mean=res.dT_mean,
                          dT_flash=res.dT_flash, converged=res.converged),
        "seconds": time.perf_counter() - t0,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 realisations instead of 16")
    ap.add_argument("--out", help="write the results with provenance to this JSON file")
    args = ap.parse_args()
    out = run(quick=args.quick)
    s, i = out["substitute"], out["inputs"]
    print(f"map {s['map_shape']} pixel {s['map_pixel'][0] * 1e6:g} µm (unit in file: "
          f"{s['unit']}), RMS height {s['map_rms_height'] * 1e6:.3f} µm, RMS gradient (finite differences) "
          f"{s['map_rms_gradient']:.3f}")
    print(f"substitute n={i['n']} dx={i['dx'] * 1e6:g} µm: RMS height {s['rms_height'] * 1e6:.3f} "
          f"µm, RMS slope {s['rms_slope_spectral']:.3f} (spectral) / {s['rms_slope']:.3f} "
          f"(discrete), window {s['window']}")
    print(f"v0 = {i['velocity']:.3g} m/s (vbar {i['vbar']:g}), F_N = {i['normal_force']:.3g} N "
          f"(Fbar {i['Fbar']:g})")
    print(" r      mu   contacts  dT_mean [K]  dT_flash [K]  iterations")
    for row in out["per_realisation"]:
        print(f"{row['realisation']:2d} {row['mu']:7.4f} {row['contact_fraction']:9.3f} "
              f"{row['dT_mean']:12.4g} {row['dT_flash']:13.4g} {row['iterations']:11d}")
    print(f"flash temperature, substitute of the map: dT_flash/T0 = "
          f"{out['flash_over_T0_mean']:.4g} ± {out['flash_over_T0_sem']:.2g} (mean ± s.e.)")
    ls = out["line_scan"]
    print(f"line scan ({ls['n']} sites, RMS slope {ls['rms_slope']:.3f}, closing tilt changed it "
          f"by {ls['rms_slope_change'] * 100:.2f} %): mu {ls['mu']:.4f}, dT_flash/T0 = "
          f"{ls['dT_flash'] / MATERIAL['T0']:.4g}")
    print(f"{out['seconds']:.1f} s")
    if args.out:
        from mdrflash.io import write_json
        from mdrflash.provenance import provenance
        write_json(args.out, dict(out, provenance=provenance(out["inputs"],
                                                             {"seconds": out["seconds"]})))
        print("wrote", args.out)


if __name__ == "__main__":
    main()
