#!/usr/bin/python3
"""E3 figure: mean absolute distance and standard deviation of each object's mesh to its CAD
model after alignment, per pipeline, with the thesis's Table 4.6 values marked.

    /usr/bin/python3 plots/e3_objects.py RESULTS_DIR     (writes figures/e3_objects.png)
"""
import sys

from aquatof_results import number, plt, save, summary

THESIS = {"house": (0.76, 0.76), "trophy_stand": (6.52, 7.35), "rubiks_cube": (7.37, 5.33)}


def main():
    d = sys.argv[1]
    rows = summary(d)
    objects = list(dict.fromkeys(r["object"] for r in rows))
    pipelines = list(dict.fromkeys(r["pipeline"] for r in rows))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    width = 0.8 / (len(pipelines) + 1)
    for k, (key, title) in enumerate([("mean_abs_m", "mean |distance| to the CAD model"),
                                      ("std_m", "standard deviation of the distance")]):
        for j, p in enumerate(pipelines):
            vals = [next((number(r, key, 1e3) for r in rows if r["object"] == o and r["pipeline"] == p),
                         float("nan")) for o in objects]
            ax[k].bar([i + j * width for i in range(len(objects))], vals, width, label="aquatof " + p)
        thesis = [THESIS.get(o, (float("nan"),) * 2)[k] for o in objects]
        ax[k].bar([i + len(pipelines) * width for i in range(len(objects))], thesis, width,
                  color="lightgray", edgecolor="black", hatch="//", label="thesis Table 4.6")
        ax[k].set_xticks([i + width * len(pipelines) / 2 for i in range(len(objects))])
        ax[k].set_xticklabels(objects)
        ax[k].set_ylabel("mm")
        ax[k].set_title(title)
        ax[k].legend(fontsize=8)
    save(fig, d, "e3_objects.png")


if __name__ == "__main__":
    main()
