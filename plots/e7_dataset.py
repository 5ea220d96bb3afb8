#!/usr/bin/python3
"""E7 figure: one frame (the middle one) of every dataset of a dataset-generation experiment,
as reported depth, one row per object and one column per other grid parameter combination, with
each dataset's valid fraction (over all its frames). Shown in 4 x 4 pixel blocks, each the mean
of its valid depths; blocks without any depth are grey.

    /usr/bin/python3 plots/e7_dataset.py RESULTS_DIR     (writes figures/e7_dataset.png)

Reads only documented files: manifest.json (experiments/README.md) and each dataset's
dataset.json and depth/NNNNNN.png (design.md's dataset layout).
"""
import json
import os
import sys

import numpy as np
from PIL import Image

from aquatof_results import plt, save


def middle_depth_m(dataset_dir):
    meta = json.load(open(os.path.join(dataset_dir, "dataset.json")))
    frame = meta["frames"][len(meta["frames"]) // 2]
    depth = np.array(Image.open(os.path.join(dataset_dir, frame["depth"]))).astype(np.float64)
    return depth / meta["depth_scale"]


def block_mean_of_valid(z, k=4):
    """k x k blocks: the mean of the valid (non-zero) depths, 0 where a block has none, so
    that sparse valid pixels stay visible at thumbnail size (plain subsampling drops them)."""
    h, w = (z.shape[0] // k) * k, (z.shape[1] // k) * k
    blocks = z[:h, :w].reshape(h // k, k, w // k, k)
    count = (blocks > 0).sum(axis=(1, 3))
    total = blocks.sum(axis=(1, 3))
    return np.where(count > 0, total / np.maximum(count, 1), 0.0)


def main():
    d = sys.argv[1]
    manifest = json.load(open(os.path.join(d, "manifest.json")))
    entries = manifest["datasets"]
    if not entries:
        sys.exit(f"{d}/manifest.json: no datasets")
    keys = list(entries[0]["parameters"].keys())
    row_key, col_keys = keys[0], keys[1:]
    rows = list(dict.fromkeys(e["parameters"][row_key] for e in entries))
    cols = list(dict.fromkeys(tuple(e["parameters"][k] for k in col_keys) for e in entries))
    fig, ax = plt.subplots(len(rows), len(cols), figsize=(1.9 * len(cols), 1.75 * len(rows)),
                           squeeze=False)
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("0.85")
    image = None
    for e in entries:
        r = rows.index(e["parameters"][row_key])
        c = cols.index(tuple(e["parameters"][k] for k in col_keys))
        z = block_mean_of_valid(middle_depth_m(os.path.join(d, e["path"])))
        image = ax[r][c].imshow(np.ma.masked_equal(z, 0.0), cmap=cmap, vmin=0.45, vmax=0.95)
        ax[r][c].text(2, 8, f"valid {100 * e['valid_fraction']:.1f} %", color="black",
                      fontsize=7)
    for r, name in enumerate(rows):
        ax[r][0].set_ylabel(name, fontsize=8)
    for c, values in enumerate(cols):
        label = "\n".join(f"{k} {v}" for k, v in zip(col_keys, values))
        ax[0][c].set_title(label, fontsize=8)
    for a in ax.flat:
        a.set_xticks([])
        a.set_yticks([])
    fig.suptitle(f"{manifest.get('experiment', 'datasets')}: reported depth of the middle frame "
                 "(grey: no depth)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 0.93, 0.97))
    bar = fig.add_axes((0.94, 0.3, 0.012, 0.4))
    fig.colorbar(image, cax=bar).set_label("reported Z (m)", fontsize=8)
    save(fig, d, "e7_dataset.png", tight=False)


if __name__ == "__main__":
    main()
