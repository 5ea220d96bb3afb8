#!/usr/bin/python3
"""E2 figure: the pool wall through the correction stages: mean absolute error and flatness per
pipeline (bars, log scale) and the distribution of signed errors (recon_PIPELINE/histogram.csv).

    /usr/bin/python3 plots/e2_stages.py RESULTS_DIR     (writes figures/e2_stages.png)
"""
import csv
import os
import sys

from aquatof_results import number, plt, save, summary


def main():
    d = sys.argv[1]
    cell0 = [r for r in summary(d) if r["cell"] == "0"]
    names = [r["pipeline"] for r in cell0]
    mae = [number(r, "mean_abs_m", 1e3) for r in cell0]
    flat = [number(r, "flatness_rms_m", 1e3) for r in cell0]
    aligned = [number(r, "aligned_mean_abs_m", 1e3) for r in cell0]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    x = range(len(names))
    ax[0].bar([i - 0.27 for i in x], mae, 0.27, label="mean |error| to the wall (known poses)")
    ax[0].bar([i for i in x], aligned, 0.27, label="mean |error| after ICP alignment (thesis protocol)")
    ax[0].bar([i + 0.27 for i in x], flat, 0.27, label="flatness (RMS to own plane)")
    ax[0].axhline(1.3, color="tab:red", ls="--", lw=1, label="thesis: mean error 1.3 mm")
    ax[0].set_yscale("log")
    ax[0].set_ylim(0.5, 1000)  # room for the legend above the bars
    ax[0].set_xticks(list(x))
    ax[0].set_xticklabels(names)
    ax[0].set_ylabel("mm")
    ax[0].legend(fontsize=8)
    ax[0].set_title("pool wall: error by pipeline")
    for name in names:
        h = os.path.join(d, "cells", "cell_0000", "recon_" + name, "histogram.csv")
        if not os.path.exists(h):
            continue
        lo, hi, n = [], [], []
        for r in csv.DictReader(open(h)):
            lo.append(float(r["bin_low_m"]))
            hi.append(float(r["bin_high_m"]))
            n.append(float(r["count"]))
        total = sum(n) or 1
        # 2 mm bins (the CSV's are 0.5 mm): marching-cubes vertices of a plane cluster at
        # sub-voxel positions, which finer bins show as spikes.
        k = max(1, int(round(0.002 / (hi[0] - lo[0])))) if lo else 1
        centres = [1e3 * (lo[i] + hi[min(i + k, len(hi)) - 1]) / 2 for i in range(0, len(lo), k)]
        counts = [sum(n[i:i + k]) / total for i in range(0, len(lo), k)]
        ax[1].plot(centres, counts, label=name, drawstyle="steps-mid")
    ax[1].set_xlabel("signed distance to the wall (mm)")
    ax[1].set_ylabel("fraction of mesh vertices (2 mm bins)")
    ax[1].set_xlim(-120, 30)
    ax[1].legend(fontsize=8)
    ax[1].set_title("error distribution")
    save(fig, d, "e2_stages.png")


if __name__ == "__main__":
    main()
