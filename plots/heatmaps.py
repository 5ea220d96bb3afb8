#!/usr/bin/python3
"""Heat-map montage: the meshes of every cell and pipeline coloured by their signed distance to
the truth (after ICP alignment when the experiment scores with known poses: the thesis's
"alignment error maps", Fig. 4.12), on the thesis's scale: green 0, red >= +20 mm, blue <= -20 mm.
Reads the images `aquatof sweep` rendered into figures/ (measure.heatmap_images: true).

    /usr/bin/python3 plots/heatmaps.py RESULTS_DIR     (writes figures/heatmaps.png)
"""
import glob
import os
import re
import sys

import matplotlib.colors as mcolors
from aquatof_results import plt, save, summary


def main():
    d = sys.argv[1]
    files = sorted(glob.glob(os.path.join(d, "figures", "cell_*_heatmap*.png")))
    if not files:
        print("no heat-map images in figures/ (measure.heatmap_images)")
        return
    rows = summary(d)
    header = list(rows[0].keys()) if rows else []
    grid_cols = header[1:header.index("pipeline")] if "pipeline" in header else []
    label_of = {int(r["cell"]): ", ".join(r[c] for c in grid_cols) for r in rows}
    cells = sorted({int(re.match(r".*cell_(\d+)_", f).group(1)) for f in files})
    found = {re.match(r".*cell_\d+_(.+)_heatmap", f).group(1) for f in files}
    # The experiment's pipeline order (summary.csv), not the file names' alphabetical one.
    pipelines = [p for p in dict.fromkeys(r.get("pipeline", "") for r in rows) if p in found]
    pipelines += sorted(found - set(pipelines))
    fig, axes = plt.subplots(len(cells), len(pipelines),
                             figsize=(2.8 * len(pipelines), 2.5 * len(cells) + 0.8), squeeze=False)
    for i, c in enumerate(cells):
        for j, p in enumerate(pipelines):
            ax = axes[i][j]
            ax.axis("off")
            match = [f for f in files if re.match(r".*cell_%04d_%s_heatmap" % (c, re.escape(p)), f)]
            if match:
                ax.imshow(plt.imread(match[0]))
                title = p if len(cells) == 1 else "%s, %s" % (label_of.get(c, "cell %d" % c), p)
                ax.set_title(title, fontsize=9)
    cmap = mcolors.LinearSegmentedColormap.from_list(
        "thesis", [(0, 0, 1), (0, 1, 1), (0, 1, 0), (1, 1, 0), (1, 0, 0)])
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=mcolors.Normalize(-20, 20))
    fig.colorbar(sm, ax=axes, orientation="horizontal", fraction=0.04, pad=0.02,
                 label="signed distance to the truth (mm)")
    out = os.path.join(d, "figures", "heatmaps.png")
    fig.savefig(out, dpi=100, bbox_inches="tight")
    print(out)


if __name__ == "__main__":
    main()
