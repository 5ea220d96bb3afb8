"""Shared helpers of the plot scripts: read an experiment's summary.csv and save a figure into
RESULTS_DIR/figures/. Only documented outputs are read (experiments/README.md)."""
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported for the scripts)


def summary(results_dir):
    """The rows of summary.csv as dicts of strings."""
    with open(os.path.join(results_dir, "summary.csv")) as f:
        return list(csv.DictReader(f))


def number(row, key, scale=1.0):
    """A float column (NaN when empty), times `scale`."""
    v = row.get(key, "")
    return float(v) * scale if v not in ("", None) else math.nan


def save(fig, results_dir, name, tight=True):
    """Writes RESULTS_DIR/figures/NAME (tight=False: the caller has laid the figure out)."""
    out = os.path.join(results_dir, "figures", name)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    if tight:
        fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(out)
