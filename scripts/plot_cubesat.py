#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""Plots of `vsfix experiment cubesat` (paper 000 Figs. 9-10) from the CSV files in DIR:
fig_force.png (operator force over time, one trial per condition at +5 mm) and fig_means.png
(mean force / torque / completion time per condition and perturbation with 95 % intervals)."""
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import plot_common  # noqa: E402
from plot_common import read  # noqa: E402

CONDITIONS = ["vision_corrected", "static", "rotational", "visp_servo"]
PERTURBATIONS = ["centre", "front", "back", "left", "right"]


def save(fig, path):
    plot_common.save(fig, path, dpi=110, tight=True)


def main(d):
    fig, ax = plt.subplots(figsize=(8, 4))
    for c in CONDITIONS:
        p = os.path.join(d, "force_%s.csv" % c)
        if os.path.exists(p):
            rows = read(p)
            ax.plot([float(r["t_s"]) for r in rows], [float(r["force_n"]) for r in rows], label=c)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("operator force (N)")
    ax.set_title("Operator force, front perturbation (+5 mm), trial 0")
    ax.legend()
    save(fig, os.path.join(d, "fig_force.png"))

    rows = read(os.path.join(d, "summary.csv"))
    metrics = [("force_mean_n", "mean force (N)"), ("torque_mean_nm", "mean torque (N m)"),
               ("completion_time_s", "completion time (s)")]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    width = 0.27
    for ax, (key, label) in zip(axes, metrics):
        for ci, c in enumerate(CONDITIONS):
            means, errs = [], []
            for pi in range(len(PERTURBATIONS)):
                v = [float(r[key]) for r in rows
                     if int(float(r["condition"])) == ci and int(float(r["perturbation"])) == pi]
                m = sum(v) / len(v) if v else 0.0
                s = (math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0)
                means.append(m)
                errs.append(1.96 * s / math.sqrt(len(v)) if v else 0.0)
            xs = [i + (ci - 1) * width for i in range(len(PERTURBATIONS))]
            ax.bar(xs, means, width, yerr=errs, capsize=3, label=c)
        ax.set_xticks(range(len(PERTURBATIONS)))
        ax.set_xticklabels(PERTURBATIONS)
        ax.set_ylabel(label)
    axes[0].legend()
    save(fig, os.path.join(d, "fig_means.png"))
    print("wrote fig_force.png, fig_means.png")


if __name__ == "__main__":
    main(sys.argv[1])
