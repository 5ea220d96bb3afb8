#!/usr/bin/python3
"""E1 figure: reported Z and valid fraction at the image centre against the true distance,
with the thesis's Table 3.2 (actual = 0.75 x measured) and its working range (~0.35-0.65 m).

    /usr/bin/python3 plots/e1_range.py RESULTS_DIR     (reads summary.csv, writes figures/e1_range.png)
"""
import sys

from aquatof_results import number, plt, save, summary


def main():
    d = sys.argv[1]
    rows = summary(d)
    dist = [number(r, "distance_m") for r in rows]
    valid = [number(r, "centre_valid_fraction") for r in rows]
    z = [number(r, "centre_reported_z_m") for r in rows]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    pts = [(a, b) for a, b, v in zip(dist, z, valid) if v > 0.5]
    ax[0].plot([p[0] for p in pts], [p[1] for p in pts], "o-", label="aquatof (centre patch, valid > 50 %)")
    thesis_actual = [0.375, 0.4125, 0.45, 0.4875, 0.525, 0.5625, 0.6, 0.6375, 0.675]
    thesis_measured = [0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9]
    ax[0].plot(thesis_actual, thesis_measured, "s", mfc="none", label="thesis Table 3.2")
    ax[0].plot([0.3, 0.9], [0.3, 0.9], ":", color="gray", label="reported = actual")
    ax[0].axhline(0.5, color="gray", lw=0.8, ls="--")
    ax[0].text(0.89, 0.485, "device minimum: 0.5 m reported", fontsize=8, color="gray", ha="right",
               va="top")
    ax[0].set_xlabel("actual distance (m)")
    ax[0].set_ylabel("reported Z (m)")
    ax[0].legend(fontsize=8)
    ax[0].set_title("reported vs actual distance under water")
    ax[1].plot(dist, valid, "o-")
    ax[1].axvspan(0.35, 0.65, color="tab:green", alpha=0.12, label="thesis working range 0.35-0.65 m")
    ax[1].set_xlabel("actual distance (m)")
    ax[1].set_ylabel("valid fraction, 41 x 41 centre patch")
    ax[1].set_ylim(-0.03, 1.05)
    ax[1].legend(fontsize=8)
    ax[1].set_title("valid depth vs distance under water")
    save(fig, d, "e1_range.png")


if __name__ == "__main__":
    main()
