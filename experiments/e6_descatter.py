#!/usr/bin/python3
"""E6 with the descattering: the hand-held pool-wall scan of E6 (scenes/pool_wall.yaml, seed 106,
15 frames, the 5 mm port) at E6's turbidities, reconstructed with the exact pipeline without and
with `--backscatter` (a reference of 8 frames of the same housing and water pointed into open
water, its own seed), scored against the wall (no alignment, tau 5 mm). Writes RESULTS/e6_descatter.csv
and the figure (plots/e6_descatter.py).

    /usr/bin/python3 experiments/e6_descatter.py AQUATOF_BINARY RESULTS_DIR [--frames N]

About 15 minutes on 2 cores. (The sweep engine has no reference capture per cell yet; this
script runs the CLI the way a user would.)
"""
import argparse
import csv
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "scenes", "pool_wall.yaml")
TURBIDITY = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0]
PORT = ["housing.port.thickness_m=0.005"]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), r.stderr))


def sets(keys):
    out = []
    for k in keys:
        out += ["--set", k]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("aquatof")
    ap.add_argument("results")
    ap.add_argument("--frames", type=int, default=15)
    a = ap.parse_args()
    os.makedirs(a.results, exist_ok=True)
    with open(SCENE) as f:
        text = f.read()
    start, end = text.index("objects:"), text.index("camera:")
    open_water = os.path.join(a.results, "open_water.yaml")
    with open(open_water, "w") as f:
        f.write(text[:start] + "objects: []\n" + text[end:])
    rows = []
    for b in TURBIDITY:
        cell = os.path.join(a.results, "b%.2f" % b)
        keys = PORT + ["medium.scattering_per_m=%g" % b]
        data, ref = os.path.join(cell, "dataset"), os.path.join(cell, "reference")
        run([a.aquatof, "render", SCENE, "--out", data, "--frames", str(a.frames), "--seed", "106",
             "--raw", "--force"] + sets(keys))
        run([a.aquatof, "render", open_water, "--out", ref, "--frames", "8", "--seed", "9106",
             "--raw", "--force"] + sets(keys))
        for name, extra in (("exact", []), ("exact_descattered", ["--backscatter", ref])):
            rec, score = os.path.join(cell, "recon_" + name), os.path.join(cell, "score_" + name)
            run([a.aquatof, "reconstruct", data, "--pipeline", "exact", "--out", rec, "--force"]
                + extra)
            run([a.aquatof, "score", rec, "--truth", data, "--out", score, "--align", "none",
                 "--tau", "0.005", "--force"])
            with open(os.path.join(score, "score.json")) as f:
                s = json.load(f)
            # An empty reconstruction scores null: an empty cell.
            rows.append({"scattering_per_m": b, "pipeline": name,
                         "mean_abs_m": "" if s.get("mean_abs_m") is None else s["mean_abs_m"],
                         "completeness_observed": s.get("completeness_observed") or 0.0})
            print("b %.2f %-18s mean abs %s m, completeness %s" %
                  (b, name, rows[-1]["mean_abs_m"], rows[-1]["completeness_observed"]), flush=True)
    with open(os.path.join(a.results, "e6_descatter.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    subprocess.run([sys.executable, os.path.join(HERE, "..", "plots", "e6_descatter.py"),
                    a.results], check=True)


if __name__ == "__main__":
    main()
