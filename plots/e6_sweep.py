#!/usr/bin/python3
"""E6 figure: accuracy, completeness and valid fraction against turbidity, one line per port
thickness and pipeline.

    /usr/bin/python3 plots/e6_sweep.py RESULTS_DIR     (writes figures/e6_sweep.png)
"""
import sys

from aquatof_results import number, plt, save, summary


def main():
    d = sys.argv[1]
    rows = summary(d)
    pipelines = list(dict.fromkeys(r["pipeline"] for r in rows))
    ports = list(dict.fromkeys(r["port_mm"] for r in rows))
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    styles = {"thesis": "--", "exact": "-"}
    for p in pipelines:
        for port in ports:
            sel = [r for r in rows if r["pipeline"] == p and r["port_mm"] == port]
            b = [float(r["scattering_per_m"]) for r in sel]
            label = "%s, %s mm port" % (p, port)
            ls = styles.get(p, "-.")
            ax[0].plot(b, [number(r, "mean_abs_m", 1e3) for r in sel], "o" + ls, label=label)
            ax[1].plot(b, [number(r, "completeness_observed") for r in sel], "o" + ls, label=label)
            if p == pipelines[0]:
                ax[2].plot(b, [number(r, "valid_fraction") for r in sel], "o-", label="%s mm port" % port)
    ax[0].set_ylabel("mean |error| to the wall (mm)")
    ax[0].set_yscale("log")
    ax[1].set_ylabel("completeness at 5 mm (of the wall in view)")
    ax[2].set_ylabel("valid fraction of the frames")
    for a in ax:
        a.set_xlabel("scattering coefficient b (1/m)")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    save(fig, d, "e6_sweep.png")


if __name__ == "__main__":
    main()
