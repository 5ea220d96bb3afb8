#!/usr/bin/python3
"""E4 figure: in air through a Perspex sheet: median and mean absolute distance of the mesh to
the scene and completeness per sheet thickness and pipeline (the thesis's Fig. 3.2: negligible).

    /usr/bin/python3 plots/e4_perspex.py RESULTS_DIR     (writes figures/e4_perspex.png)
"""
import sys

from aquatof_results import number, plt, save, summary


def main():
    d = sys.argv[1]
    rows = summary(d)
    pipelines = list(dict.fromkeys(r["pipeline"] for r in rows))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for p in pipelines:
        sel = [r for r in rows if r["pipeline"] == p]
        t = [float(r["perspex_mm"]) for r in sel]
        line, = ax[0].plot(t, [number(r, "median_abs_m", 1e3) for r in sel], "o-", label=p + ", median")
        ax[0].plot(t, [number(r, "mean_abs_m", 1e3) for r in sel], "s--", color=line.get_color(),
                   mfc="none", label=p + ", mean")
        ax[1].plot(t, [number(r, "completeness_observed") for r in sel], "o-", label=p)
    ax[0].set_xlabel("Perspex thickness (mm)")
    ax[0].set_ylabel("|distance| of the mesh to the scene (mm)")
    ax[0].set_title("in air through a sheet touching the face")
    ax[1].set_xlabel("Perspex thickness (mm)")
    ax[1].set_ylabel("completeness at tau (of the scene in view)")
    ax[1].set_ylim(0, 1)
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    save(fig, d, "e4_perspex.png")


if __name__ == "__main__":
    main()
