#!/usr/bin/env python3
"""The paper's Fig. 1(b, c) with granframe's Laplace-Young solver -> docs/figures/laplace_young_*.png.

(b) capillary force against gap, from the solver (circles) and the paper's exponential law
(Eqs. 4-7, c = 0.9, h(r) = r^(-1/2); lines) for its volumes and size ratios; (c) the solver's
forces over kappa R against the gap over lambda. Fits c to the solver (least squares of the
relative force error over all cases, contact to rupture) and prints, as a Markdown table, the
error of kappa R at contact (gamma = kappa / 2 pi, theta = 0) and the fitted c of every case.

Usage: plot_laplace_young.py [--solver PATH] [--outdir DIR] [--points N]
Needs numpy, scipy and matplotlib: run with /usr/bin/python3 (Debian's).
PATH defaults to build/bin/granframe_laplace_young, built with granframe.
"""
import argparse
import math
import os
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import minimize_scalar  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KAPPA = 0.4  # N/m, the paper's Table 1; theta = 0, so gamma = kappa / 2 pi
GAMMA = KAPPA / (2 * math.pi)
# The paper's pairs (d = 1 and 2 mm spheres: r = 1, 1.5, 2 from a 1 mm sphere) and volumes.
RADII = [(0.5e-3, 0.5e-3), (0.5e-3, 0.75e-3), (0.5e-3, 1.0e-3)]
TABLE_ONLY = [(1.0e-3, 1.0e-3)]  # the 2 mm pair: in the table of errors, not in the crowded figure
VOLUMES = [1e-12, 1e-11, 1e-10]


def solver_curve(solver, r1, r2, volume, points):
    """Gap (m) and force (N) from contact to rupture, and the rupture gap."""
    out = subprocess.run([solver, "curve", repr(r1), repr(r2), "0", repr(volume), str(points)],
                         check=True, capture_output=True, text=True).stdout
    rows = np.array([[float(x) for x in line.split()] for line in out.strip().splitlines()])
    return rows[:, 0], 2 * math.pi * GAMMA * rows[:, 1]


def paper_law(gap, r1, r2, volume, c):
    """Eqs. (4)-(7) with theta = 0: -kappa R exp(-gap/lambda) up to (1 + theta/2) V^(1/3)."""
    R = math.sqrt(r1 * r2)
    harmonic = 2 * r1 * r2 / (r1 + r2)
    ratio = max(r1 / r2, r2 / r1)
    lam = c * ratio ** -0.5 * math.sqrt(volume / harmonic)
    force = KAPPA * R * np.exp(-np.maximum(gap, 0) / lam)
    return np.where(gap <= volume ** (1 / 3), force, 0.0), lam


def fit_c(cases):
    def misfit(c):
        return sum(np.sum((paper_law(g, r1, r2, v, c)[0] / f - 1) ** 2) for (r1, r2, v, g, f) in cases)
    return minimize_scalar(misfit, bounds=(0.3, 2.0), method="bounded").x


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solver", default=os.path.join(ROOT, "build", "bin", "granframe_laplace_young"))
    ap.add_argument("--outdir", default=os.path.join(ROOT, "docs", "figures"))
    ap.add_argument("--points", type=int, default=25)
    args = ap.parse_args()

    cases, extra = [], []
    for r1, r2 in RADII + TABLE_ONLY:
        for v in VOLUMES:
            g, f = solver_curve(args.solver, r1, r2, v, args.points)
            (cases if (r1, r2) in RADII else extra).append((r1, r2, v, g, f))
    c_all = fit_c(cases + extra)

    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (r1, r2, v, g, f) in enumerate(cases):
        col = colours[k % len(colours)]
        label = f"r = {max(r1, r2) / min(r1, r2):.1f}, V = {v:.0e} m³"
        ax[0].plot(g * 1e3, f * 1e3, "o", mfc="none", color=col, ms=4, label=label)
        gg = np.linspace(0, v ** (1 / 3), 200)
        ax[0].plot(gg * 1e3, paper_law(gg, r1, r2, v, 0.9)[0] * 1e3, "-", color=col, lw=1)
        R = math.sqrt(r1 * r2)
        lam = paper_law(g, r1, r2, v, 0.9)[1]
        ax[1].plot(g / lam, f / (KAPPA * R), "o", mfc="none", color=col, ms=4)
    x = np.linspace(0, 4.5, 200)
    ax[1].plot(x, np.exp(-x), "k-", lw=1, label="exp(−δn/λ), c = 0.9")
    ax[0].set_xlabel("gap δn (mm)")
    ax[0].set_ylabel("capillary force (mN)")
    ax[0].set_title("(b) Laplace–Young (circles), Eq. 4–7 with c = 0.9 (lines)")
    ax[0].legend(fontsize=7)
    ax[1].set_xlabel("δn / λ")
    ax[1].set_ylabel("f / (κR)")
    ax[1].set_yscale("log")
    ax[1].set_title("(c) the solver's forces, scaled")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(args.outdir, exist_ok=True)
    fig.savefig(os.path.join(args.outdir, "laplace_young_fig1.png"), dpi=130)

    print(f"c fitted to all cases: {c_all:.3f} (the paper: 0.9)\n")
    print("| R1 (mm) | R2 (mm) | V (m³) | LY force at contact (mN) | κR (mN) | κR error | c fitted | rupture gap / V^(1/3) |")
    print("|---|---|---|---|---|---|---|---|")
    for (r1, r2, v, g, f) in cases + extra:
        kr = KAPPA * math.sqrt(r1 * r2)
        c_case = fit_c([(r1, r2, v, g, f)])
        print(f"| {r1 * 1e3:.2f} | {r2 * 1e3:.2f} | {v:.0e} | {f[0] * 1e3:.4f} | {kr * 1e3:.4f} | "
              f"{100 * (kr / f[0] - 1):+.1f} % | {c_case:.3f} | {g[-1] / v ** (1 / 3):.3f} |")


if __name__ == "__main__":
    main()
