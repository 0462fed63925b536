"""A small demonstration run: one profile, a few (v̄, F̄), a readable table with provenance."""

import time

import numpy as np

from . import paper
from .material import Material
from .provenance import provenance
from .solver import slide
from .surface import self_affine_profiles

#: the paper's set-up (:mod:`mdrflash.paper`) at H = 0.7
DEMO = dict(n=paper.N, dx=paper.DX, rms_height=paper.RMS_HEIGHT, hurst=paper.MAP_HURST,
            seed=paper.SEED, shear_modulus=paper.SHEAR_MODULUS, viscosity=paper.VISCOSITY,
            lambda_star=paper.LAMBDA_STAR)


def run_demo(quick=True):
    """Slide over H = 0.7 profiles at a grid of (v̄, F̄); return the table as text."""
    p = dict(DEMO, realisations=4 if quick else 50)
    t0 = time.perf_counter()
    Z = self_affine_profiles(p["n"], p["dx"], p["rms_height"], p["hurst"], p["realisations"],
                             p["seed"])
    mat = Material(p["shear_modulus"], p["viscosity"], lambda_star=p["lambda_star"])
    lines = ["mdrflash demo: Kelvin MDR chain on self-affine profiles (Heise 2015)",
             f"n={p['n']}  dx={p['dx']:g} m  h={p['rms_height']:g} m  H={p['hurst']}  "
             f"G={p['shear_modulus']:g} Pa  eta0={p['viscosity']:g} Pa s  "
             f"lambda*={p['lambda_star']:g} W/(m K)  realisations={p['realisations']}",
             "",
             f"{'vbar':>7} {'Fbar':>7} {'mu/g (iso)':>11} {'mu/g (th)':>10} {'Nc/N':>8} "
             f"{'dTflash/T0':>11} {'dTmean/T0':>10} {'converged':>9}"]
    for vb in (0.1, 1.0, 10.0):
        for fb in (0.5, 5.0):
            iso = slide(Z, p["dx"], mat, vbar=vb, Fbar=fb, isothermal=True)
            th = slide(Z, p["dx"], mat, vbar=vb, Fbar=fb, isothermal=False, strict=False)
            g = np.array([r.rms_slope for r in iso])
            ok = [r.converged for r in th]
            mean = lambda rs, key: np.nanmean([getattr(r, key) for r in rs])  # noqa: E731
            lines.append(
                f"{vb:7.3g} {fb:7.3g} {np.mean([r.mu for r in iso] / g):11.4f} "
                f"{np.nanmean([r.mu for r in th] / g):10.4f} {mean(th, 'contact_fraction'):8.4f} "
                f"{mean(th, 'dT_flash') / mat.T0:11.3e} {mean(th, 'dT_mean') / mat.T0:10.3e} "
                f"{sum(ok):>4d}/{len(ok):<4d}")
    seconds = time.perf_counter() - t0
    prov = provenance(parameters=p, timings={"total_s": round(seconds, 3)})
    lines += ["", f"mdrflash {prov['version']}  commit {prov['git_commit']}  "
                  f"{prov['created']}  {seconds:.2f} s"]
    return "\n".join(lines)
