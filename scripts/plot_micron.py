#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""Plots of `vsfix experiment micron` (matplotlib): the tip traces of trial 0 over the target, one
panel per task and condition (like Figs. 11-14 of paper 003), and the mean 3D / 2D RMS error with
standard deviations (like Figs. 9-10). Reads the CSV files in DIR; writes fig_traces.png and
fig_rms.png there, each atomically (temporary file + rename)."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from plot_common import read, save  # noqa: E402

TASKS = ["hold_still", "circle", "move_hold", "vein"]
CONDITIONS = ["unaided", "shelving", "soft", "hard"]
TITLES = {"hold_still": "Hold still", "circle": "Circle tracing", "move_hold": "Move and hold",
          "vein": "Vein tracing"}




def traces(folder):
    fig, axes = plt.subplots(len(TASKS), len(CONDITIONS), figsize=(13, 13))
    for r, task in enumerate(TASKS):
        target = read(os.path.join(folder, f"target_{task}.csv"))
        for c, cond in enumerate(CONDITIONS):
            ax = axes[r][c]
            parts = {}
            for row in target:
                parts.setdefault(row["part"], []).append((float(row["x_m"]) * 1e6,
                                                          float(row["y_m"]) * 1e6))
            for pts in parts.values():
                xs, ys = zip(*pts)
                if len(pts) == 1:
                    ax.plot(xs, ys, "o", color="#9be39b", markersize=14)
                else:
                    ax.plot(xs, ys, "-", color="#9be39b", linewidth=6)
            trace = read(os.path.join(folder, f"trace_{task}_{cond}.csv"))
            ax.plot([float(t["x_m"]) * 1e6 for t in trace], [float(t["y_m"]) * 1e6 for t in trace],
                    "-", color="black", linewidth=0.5)
            ax.set_aspect("equal", adjustable="datalim")
            ax.tick_params(labelsize=7)
            if r == 0:
                ax.set_title(cond, fontsize=10)
            if c == 0:
                ax.set_ylabel(f"{TITLES[task]}\ny (um)", fontsize=9)
            if r == len(TASKS) - 1:
                ax.set_xlabel("x (um)", fontsize=9)
    fig.suptitle("Tip traces (trial 0) over the virtual fixture (green)")
    fig.tight_layout()
    out = os.path.join(folder, "fig_traces.png")
    save(fig, out)
    return out


def rms(folder):
    rows = read(os.path.join(folder, "summary.csv"))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    width = 0.2
    for ax, key, title in [(axes[0], "rms_3d_m", "3D RMS error"), (axes[1], "rms_2d_m", "2D RMS error")]:
        for c, cond in enumerate(CONDITIONS):
            means, sds = [], []
            for t in range(len(TASKS)):
                v = [float(r[key]) * 1e6 for r in rows
                     if int(float(r["task"])) == t and int(float(r["condition"])) == c]
                m = sum(v) / len(v)
                sd = (sum((x - m) ** 2 for x in v) / (len(v) - 1)) ** 0.5 if len(v) > 1 else 0.0
                means.append(m)
                sds.append(sd)
            xs = [t + (c - 1.5) * width for t in range(len(TASKS))]
            ax.bar(xs, means, width, yerr=sds, capsize=3, label=cond)
        ax.set_xticks(range(len(TASKS)))
        ax.set_xticklabels([TITLES[t] for t in TASKS])
        ax.set_ylabel("error (um)")
        ax.set_title(f"Mean {title} over trials (bars: standard deviation)")
        ax.legend()
    fig.tight_layout()
    out = os.path.join(folder, "fig_rms.png")
    save(fig, out)
    return out


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_micron.py DIR")
    folder = sys.argv[1]
    print("plots: " + ", ".join([traces(folder), rms(folder)]))


if __name__ == "__main__":
    main()
