#!/usr/bin/python3
"""E8 figure: the under-water pinhole calibration against the refractive model over the distance
of the wall, one row per housing (air gap, port tilt), one marker per calibration distance (shaded): (a) the mean
absolute distance of each mesh to the wall, (b) its flatness, (c) each model's reprojection error
of the wall's true points. The pinhole's focal length over the device's in-air one is in the
row titles.

    /usr/bin/python3 plots/e8_calibration_distance.py RESULTS_DIR   (figures/e8_calibration_distance.png)
"""
import math
import sys

from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, ScalarFormatter

from aquatof_results import number, plt, save, summary

def minor_label(value, _position):
    """Labels the minor ticks 2, 3 and 5 of each decade only: all of them crowd the axis."""
    if value <= 0:
        return ""
    mantissa = value / 10 ** math.floor(math.log10(value))
    return "%g" % value if any(abs(mantissa - m) < 1e-6 for m in (2, 3, 5)) else ""


# Colour: the pipeline (a, b) or the calibration distance (c, and the shading); marker and line:
# the calibration distance (a, b).
PIPELINE_COLOURS = {"thesis": "tab:orange", "pinhole": "tab:blue", "exact": "black"}
COLOURS = ["tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown"]
MARKERS = [("o", "-"), ("s", "--"), ("^", ":"), ("v", "-."), ("D", "-")]


def main():
    d = sys.argv[1]
    rows = summary(d)
    pipelines = list(dict.fromkeys(r["pipeline"] for r in rows))
    calibrations = list(dict.fromkeys(r["calibration_m"] for r in rows))
    # One row per housing (the "housing" axis; older results: "port_tilt_deg").
    key = "housing" if "housing" in rows[0] else "port_tilt_deg"
    housings = list(dict.fromkeys(r.get(key, "0") for r in rows))
    fig, axes = plt.subplots(len(housings), 3, figsize=(17, 4.6 * len(housings)), squeeze=False)

    for ax, housing in zip(axes, housings):
        sub = [r for r in rows if r.get(key, "0") == housing]

        def series(p, c, key, scale=1.0):
            sel = [r for r in sub if r["pipeline"] == p and r["calibration_m"] == c]
            return [float(r["distance_m"]) for r in sel], [number(r, key, scale) for r in sel]

        refractive_max = 0.0
        for i, c in enumerate(calibrations):
            colour = COLOURS[i % len(COLOURS)]
            for a in ax:
                a.axvline(float(c), color=colour, alpha=0.15, lw=8)
            m, ls = MARKERS[i % len(MARKERS)]
            for p in pipelines:
                style = dict(color=PIPELINE_COLOURS.get(p, "grey"), marker=m, ls=ls, mfc="none",
                             ms=5 + 2 * i, alpha=0.85)
                x, y = series(p, c, "mean_abs_m", 1e3)
                ax[0].plot(x, y, **style)
                x, y = series(p, c, "flatness_rms_m", 1e3)
                ax[1].plot(x, y, **style)
            # The thesis and pinhole pipelines share the pinhole calibration: one line for it.
            if "pinhole" in pipelines:
                x, y = series("pinhole", c, "reprojection_rms_px")
                ax[2].plot(x, y, "o--", color=colour, label="pinhole calibrated at %s m" % c)
            if "exact" in pipelines:
                x, y = series("exact", c, "reprojection_rms_px")
                refractive_max = max([refractive_max] + [v for v in y if not math.isnan(v)])

        ratios = ["%.4f" % number(r, "calib_fx_ratio") for r in sub
                  if r["pipeline"] == "pinhole" and not math.isnan(number(r, "calib_fx_ratio"))]
        ratios = list(dict.fromkeys(ratios))
        name = housing if key == "housing" else "port tilted %s deg" % housing
        ax[1].set_title("%s: the under-water pinhole (fx / fx_air = %s) against the refractive "
                        "model (exact); shaded: the calibration distances"
                        % (name, " / ".join(ratios)), fontsize=10, fontweight="bold")
        ax[0].set_ylabel("mean |distance| of the mesh to the wall (mm)")
        ax[0].set_yscale("log")
        ax[1].set_ylabel("flatness: RMS distance to the mesh's own plane (mm)")
        ax[1].set_yscale("log")
        for a in ax[:2]:
            a.yaxis.set_major_formatter(ScalarFormatter())
            a.yaxis.set_minor_formatter(FuncFormatter(minor_label))
            a.tick_params(axis="y", which="minor", labelsize=7)
        ax[2].set_ylabel("reprojection RMS of the wall's true points (px)")
        ax[2].set_ylim(bottom=0)
        if "exact" in pipelines:
            ax[2].text(0.03, 0.04,
                       "refractive model (Ceres calibration): at most %.1e px" % refractive_max,
                       transform=ax[2].transAxes, fontsize=8)
        for a in ax:
            a.set_xlabel("distance of the wall (m)")
            a.grid(alpha=0.3, which="both")
        ax[2].legend(fontsize=7, loc="upper right")
    # One legend for (a) and (b) of every row: colour = pipeline, marker and line = calibration.
    handles = [Line2D([], [], color=PIPELINE_COLOURS.get(p, "grey"), lw=2, label=p)
               for p in pipelines]
    for i, c in enumerate(calibrations):
        m, ls = MARKERS[i % len(MARKERS)]
        handles.append(Line2D([], [], color="grey", marker=m, ls=ls, mfc="none", ms=5 + 2 * i,
                              label="calibrated at %s m" % c))
    fig.suptitle("E8: the thesis's under-water pinhole calibration away from its calibration "
                 "distance, by housing (air gap, port tilt)", fontsize=13,
                 y=1 - 0.12 / (4.6 * len(housings)), va="top")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.85 / (4.6 * len(housings))))
    fig.legend(handles=handles, ncol=len(handles), fontsize=10, loc="upper center",
               bbox_to_anchor=(0.5, 1 - 0.45 / (4.6 * len(housings))), frameon=False)
    save(fig, d, "e8_calibration_distance.png", tight=False)


if __name__ == "__main__":
    main()
