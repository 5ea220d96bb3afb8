#!/usr/bin/python3
"""Preview of one frame of an aquatof dataset: reported depth, IR amplitude and the
invalid-reason map, side by side.

    /usr/bin/python3 plots/frame_preview.py DATASET [FRAME] [--out PNG] [--ir8 PNG]

Reads only the documented dataset files: depth/NNNNNN.png (uint16 mm), ir/NNNNNN.png (uint16 DN),
dataset.json, and the invalid_reason channel of exr/NNNNNN.exr through python/aquatof_io.py
(OpenImageIO; without it the map is left out). Depth and IR are scaled from their 1st to their
99th percentile, so that a few bright particle returns near the port do not wash the wall out.
--ir8 also writes the IR frame as an 8-bit PNG with the same scaling, which any image viewer
shows (the uint16 IR PNG holds tens of DN out of 65535 and looks black).
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from PIL import Image  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))


def read_png16(path):
    return np.array(Image.open(path)).astype(np.float64)


def robust_range(values):
    """The 1st and 99th percentiles of the finite values (a range of at least 1 unit)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return 0.0, 1.0
    lo, hi = np.percentile(finite, [1, 99])
    return lo, max(hi, lo + 1e-9)


def invalid_reasons(dataset, frame):
    """The invalid_reason channel, or None when OpenImageIO is not installed."""
    try:
        import aquatof_io
    except ImportError:
        return None
    return aquatof_io.read_exr(os.path.join(dataset, frame["exr"]))["invalid_reason"]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dataset")
    p.add_argument("frame", nargs="?", type=int, default=0)
    p.add_argument("--out", default=None, help="PNG to write (default DATASET/preview_NNNNNN.png)")
    p.add_argument("--ir8", default=None, help="also write the IR frame as an 8-bit PNG here")
    a = p.parse_args()
    meta_path = os.path.join(a.dataset, "dataset.json")
    if not os.path.exists(meta_path):
        sys.exit(f"{meta_path}: not an aquatof dataset (no dataset.json)")
    meta = json.load(open(meta_path))
    frame = meta["frames"][a.frame]
    depth = read_png16(os.path.join(a.dataset, frame["depth"])) / meta["depth_scale"]
    ir = read_png16(os.path.join(a.dataset, frame["ir"]))
    reasons = invalid_reasons(a.dataset, frame)
    valid = depth > 0

    panels = 2 if reasons is None else 3
    fig, ax = plt.subplots(1, panels, figsize=(5.5 * panels, 4.2))
    d = np.where(valid, depth, np.nan)
    lo, hi = robust_range(d)
    im = ax[0].imshow(d, cmap="viridis", vmin=lo, vmax=hi)
    ax[0].set_title(f"reported Z (m), {100 * valid.mean():.1f} % valid")
    fig.colorbar(im, ax=ax[0], fraction=0.046)
    ir_lo, ir_hi = robust_range(ir)
    im = ax[1].imshow(ir, cmap="gray", vmin=ir_lo, vmax=ir_hi)
    ax[1].set_title("IR amplitude (DN), 1st-99th percentile")
    fig.colorbar(im, ax=ax[1], fraction=0.046)
    if reasons is not None:
        names = [meta["invalid_reason_codes"][str(c)] for c in range(len(meta["invalid_reason_codes"]))]
        colours = ["#ffffff", "#000000", "#7f7f7f", "#d62728", "#1f77b4", "#ff7f0e", "#e377c2",
                   "#8c564b", "#9467bd"][: len(names)]
        norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, len(names))
        im = ax[2].imshow(reasons, cmap=ListedColormap(colours), norm=norm, interpolation="nearest")
        ax[2].set_title("invalid reason (exr/)")
        bar = fig.colorbar(im, ax=ax[2], fraction=0.046, ticks=range(len(names)))
        bar.ax.set_yticklabels([n.replace("_", " ") for n in names], fontsize=7)
    for x in ax:
        x.set_xticks([])
        x.set_yticks([])
    medium = meta.get("medium", {}).get("kind", "?")
    fig.suptitle(f"{a.dataset}  frame {a.frame}  ({medium})")
    out = a.out or os.path.join(a.dataset, f"preview_{a.frame:06d}.png")
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(out, dpi=90)
    print(out)
    if a.ir8:
        scaled = np.clip((ir - ir_lo) / (ir_hi - ir_lo), 0.0, 1.0)
        Image.fromarray(np.round(255 * scaled).astype(np.uint8)).save(a.ir8)
        print(a.ir8)


if __name__ == "__main__":
    main()
