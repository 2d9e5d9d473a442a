#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""What the plot scripts share: reading a CSV of the study's traces and writing a PNG atomically
(temporary file + rename, so a reader never sees half a plot)."""
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def save(fig, path, dpi=80, tight=False):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight" if tight else None)
    plt.close(fig)
    os.replace(tmp, path)
