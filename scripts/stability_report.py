#!/usr/bin/env python3
"""Plots the stability map measured by bench/lava_stability.

usage: stability_report.py stability_map.csv OUT.png
Left: the controller's margin (largest stable fixed step / the controller's step) against thickness, one panel per
velocity model and particle spacing, one line per slope. Right: the largest stable step in units of the 5-point
diffusive step against k dx, with docs/physics.md D's lattice gains of the Green kernel.
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# docs/physics.md D: measured gain of the discrete Green kernel over FTCS, by k dx.
SHEET_GAIN = [(0.1, 846), (0.3, 104), (0.5, 41), (1, 12.5), (2, 3.5), (3, 1.8), (5, 1.15)]


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    rows = [r for r in csv.DictReader(open(sys.argv[1])) if float(r["mu_pa_s"]) == 1000]
    for r in rows:
        for k in ("h_m", "dx_m", "slope_deg", "x_controller", "x_diff", "k_dx"):
            r[k] = float(r[k])
        r["lower_bound"] = r["lower_bound"] == "1"
    models = sorted({r["model"] for r in rows})
    dxs = sorted({r["dx_m"] for r in rows})
    fig = plt.figure(figsize=(15, 3.2 * len(models)))
    grid = fig.add_gridspec(len(models), len(dxs) + 1)
    for mi, m in enumerate(models):
        for di, dx in enumerate(dxs):
            ax = fig.add_subplot(grid[mi, di])
            lines = defaultdict(list)
            for r in rows:
                if r["model"] == m and r["dx_m"] == dx:
                    lines[r["slope_deg"]].append(r)
            for slope, rs in sorted(lines.items()):
                rs.sort(key=lambda r: r["h_m"])
                line, = ax.loglog([r["h_m"] for r in rs], [r["x_controller"] for r in rs], "o-",
                                  label=f"{slope:g} deg")
                lb = [r for r in rs if r["lower_bound"]]
                ax.loglog([r["h_m"] for r in lb], [r["x_controller"] for r in lb], "^", color=line.get_color(),
                          markersize=10)
            ax.axhline(1, color="k", lw=0.8)
            ax.set_title(f"{m}, dx = {dx:g} m")
            ax.set_xlabel("thickness h [m]")
            ax.set_ylabel("stable step / controller step")
            ax.grid(True, which="both", alpha=0.3)
            if di == 0:
                ax.legend(fontsize=7, title="slope (^ = lower bound)", title_fontsize=7)
    ax = fig.add_subplot(grid[:, len(dxs)])
    for m, mark in zip(models, "os"):
        rs = [r for r in rows if r["model"] == m]
        ax.loglog([r["k_dx"] for r in rs], [r["x_diff"] for r in rs], mark, alpha=0.6, label=f"{m} (measured)")
    ax.loglog([g[0] for g in SHEET_GAIN], [g[1] for g in SHEET_GAIN], "k--", label="Green lattice gain, docs/physics.md D")
    ax.set_xlabel("k dx = sqrt(alpha) dx / h")
    ax.set_ylabel("largest stable step / (3 mu dx^2 / (4 rho g h^3))")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=75)
    print("wrote", sys.argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main())
