#!/usr/bin/python3
"""E6 with the descattering (experiments/e6_descatter.py): accuracy and completeness against
turbidity, the exact pipeline without and with --backscatter.

    /usr/bin/python3 plots/e6_descatter.py RESULTS_DIR     (reads e6_descatter.csv, writes
                                                            figures/e6_descatter.png)
"""
import csv
import os
import sys

from aquatof_results import number, plt, save


def main():
    d = sys.argv[1]
    with open(os.path.join(d, "e6_descatter.csv")) as f:
        rows = list(csv.DictReader(f))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.2))
    labels = {"exact": "exact", "exact_descattered": "exact, descattered (--backscatter)"}
    for p in dict.fromkeys(r["pipeline"] for r in rows):
        sel = [r for r in rows if r["pipeline"] == p]
        b = [float(r["scattering_per_m"]) for r in sel]
        ls = "-" if p == "exact" else "--"
        ax[0].plot(b, [number(r, "mean_abs_m", 1e3) for r in sel], "o" + ls, label=labels.get(p, p))
        ax[1].plot(b, [number(r, "completeness_observed") for r in sel], "o" + ls,
                   label=labels.get(p, p))
    ax[0].set_ylabel("mean |error| to the wall (mm)")
    ax[0].set_yscale("log")
    ax[1].set_ylabel("completeness at 5 mm (of the wall in view)")
    ax[1].set_ylim(0, 1.02)
    for a in ax:
        a.set_xlabel("scattering coefficient b (1/m)")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("E6, 5 mm port: the pool-wall scan with and without the near-field subtraction")
    save(fig, d, "e6_descatter.png")


if __name__ == "__main__":
    main()
