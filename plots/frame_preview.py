#!/usr/bin/python3
"""Preview of one frame of an aquatof dataset: reported depth, IR amplitude and the
invalid-reason map, side by side.

    /usr/bin/python3 plots/frame_preview.py DATASET [FRAME] [--out PNG]

Reads only the documented dataset files: depth/NNNNNN.png (uint16 mm), ir/NNNNNN.png and
dataset.json (for the invalid-reason codes, which are recomputed from depth == 0 here only as
valid / invalid since the PNGs do not carry them).
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402


def read_png16(path):
    return np.array(Image.open(path)).astype(np.float64)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dataset")
    p.add_argument("frame", nargs="?", type=int, default=0)
    p.add_argument("--out", default=None, help="PNG to write (default DATASET/preview_NNNNNN.png)")
    a = p.parse_args()
    meta_path = os.path.join(a.dataset, "dataset.json")
    if not os.path.exists(meta_path):
        sys.exit(f"{meta_path}: not an aquatof dataset (no dataset.json)")
    meta = json.load(open(meta_path))
    frame = meta["frames"][a.frame]
    depth = read_png16(os.path.join(a.dataset, frame["depth"])) / meta["depth_scale"]
    ir = read_png16(os.path.join(a.dataset, frame["ir"]))
    valid = depth > 0
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    d = np.where(valid, depth, np.nan)
    lo, hi = (np.nanpercentile(d, [1, 99]) if valid.any() else (0, 1))
    im = ax[0].imshow(d, cmap="viridis", vmin=lo, vmax=hi)
    ax[0].set_title(f"reported Z (m), {100 * valid.mean():.1f} % valid")
    fig.colorbar(im, ax=ax[0], fraction=0.046)
    im = ax[1].imshow(np.log10(1 + ir), cmap="gray")
    ax[1].set_title("IR amplitude, log10(1 + DN)")
    fig.colorbar(im, ax=ax[1], fraction=0.046)
    for x in ax:
        x.set_xticks([])
        x.set_yticks([])
    medium = meta.get("medium", {}).get("kind", "?")
    fig.suptitle(f"{a.dataset}  frame {a.frame}  ({medium})")
    out = a.out or os.path.join(a.dataset, f"preview_{a.frame:06d}.png")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print(out)


if __name__ == "__main__":
    main()
