#!/usr/bin/python3
"""E5 figure: the fraction of an object's pixels that return depth under water, per object
(the thesis's Table 4.3: black rubber returns nothing).

    /usr/bin/python3 plots/e5_materials.py RESULTS_DIR     (writes figures/e5_materials.png)
"""
import sys

from aquatof_results import number, plt, save, summary


def main():
    d = sys.argv[1]
    rows = summary(d)
    names = [r["object"] for r in rows]
    valid = [number(r, "centre_hit_valid_fraction") for r in rows]
    fig, ax = plt.subplots(figsize=(9, 4))
    colours = ["black" if "rubber" in n else "tab:blue" for n in names]
    ax.bar(range(len(names)), valid, color=colours)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=30, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("valid fraction of the object's pixels")
    ax.set_title("valid depth per material, 0.5 m under water")
    save(fig, d, "e5_materials.png")


if __name__ == "__main__":
    main()
