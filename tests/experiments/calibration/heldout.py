#!/usr/bin/python3
"""Held-out housings for the joint calibration (calibration/README.md, "Honest uncertainty").

For each housing (air gap, port tilt, port thickness, water temperature) it renders board views
under water and one in-air set of the bare camera, runs

    aquatof calibrate WATER --model refractive --air AIR --use-depth --out calib.json

and compares the estimate with the rendered truth: error / std (z) of the air gap, of the port
normal (the angle between the estimated and the true normal over the std of the normal, which is
the square root of a sum of two squared z-scores: RMS 1, never negative), of each tilt angle
and of fx.

usage: heldout.py AQUATOF_BINARY OUT_DIR [--cases N] [--views N] [--seed S] [--air-intrinsics]
                  [--example]
  The held-out housings have no window limit (window_m [0, 0]: the window is detection's
  matter). --example: issue 17's one housing instead (air gap 7 mm, 8 mm PMMA, tilt [2.5, -1.5]
  deg, fresh water at 15 C, the default 6.5 x 5.5 mm window), 36 views at 0.38-0.58 m, yaw up
  to 25 deg and pitch up to 20 deg, the in-air set from the same poses.
  --air-intrinsics: calibrate the in-air set alone (--model pinhole) and pass it as a prior
  instead of --air.
Prints a table (markdown) and writes OUT_DIR/heldout.csv. Deterministic for a seed.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np

# The Kinect v2's nominal in-air intrinsics (core's Intrinsics::KinectV2), used only to keep
# every generated board inside the image.
FX, CX, CY, W, H = 365.4, 260.4, 205.1, 512, 424
BOARD_HALF = (0.105 + 0.015, 0.12 + 0.015)  # 7 x 8 squares of 30 mm, margin one half square


def rot(rx, ry, rz):
    rx, ry, rz = np.radians([rx, ry, rz])
    Rx = np.array([[1, 0, 0], [0, np.cos(rx), -np.sin(rx)], [0, np.sin(rx), np.cos(rx)]])
    Ry = np.array([[np.cos(ry), 0, np.sin(ry)], [0, 1, 0], [-np.sin(ry), 0, np.cos(ry)]])
    Rz = np.array([[np.cos(rz), -np.sin(rz), 0], [np.sin(rz), np.cos(rz), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def quat(R):
    w = np.sqrt(max(0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    return (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w), w


def inside(R, t, f, margin):
    for sx in (-1, 1):
        for sy in (-1, 1):
            p = R @ np.array([sx * BOARD_HALF[0], sy * BOARD_HALF[1], 0]) + t
            u, v = CX + f * p[0] / p[2], CY + f * p[1] / p[2]
            if not (margin <= u <= W - 1 - margin and margin <= v <= H - 1 - margin):
                return False
    return True


def poses(rng, count, near, far, yaw, pitch, f, margin=12):
    """camera_from_board poses: directions over the image, distances near-far, yaw/pitch up to
    the limits; each pulled toward the image centre until the whole board is inside."""
    out = []
    for i in range(count):
        rx, ry, rz = rng.uniform(-pitch, pitch), rng.uniform(-yaw, yaw), rng.uniform(-15, 15)
        z = near + (far - near) * ((i % 4) / 3.0)
        a = i * 2.399963229728653
        r = math.sqrt((i + 0.5) / count)
        R = rot(rx, ry, rz)
        for shrink in np.arange(1.0, -0.01, -0.05):
            t = np.array([shrink * r * 0.45 * z * math.cos(a), shrink * r * 0.38 * z * math.sin(a), z])
            if inside(R, t, f, margin):
                break
        out.append((R, t))
    return out


def write_poses(path, views):
    with open(path, "w") as fh:
        for i, (R, t) in enumerate(views):
            Rw, tw = R.T, -R.T @ t
            fh.write(" ".join([str(i)] + ["%.12f" % v for v in (*tw, *quat(Rw))]) + "\n")


def scene(path, poses_file, housing, seed):
    with open(path, "w") as fh:
        fh.write("format: aquatof-scene/1\n")
        if housing:
            window = "" if housing.get("window", False) else ", window_m: [0, 0]"
            fh.write("housing: {air_gap_m: %.6f, port: {material: pmma, thickness_m: %.6f}, "
                     "tilt_deg: [%.4f, %.4f]%s}\n" % (housing["gap"], housing["thickness"],
                                                     housing["tilt"][0], housing["tilt"][1], window))
            fh.write("medium: {kind: water, temperature_c: %.2f}\n" % housing["temperature"])
        else:
            fh.write("medium: {kind: air}\n")
        fh.write("objects:\n  - asset: builtin:checkerboard\n    pose: {translation_m: [0, 0, 0]}\n")
        fh.write("render: {seed: %d}\n" % seed)
        fh.write("camera: {trajectory: file, path: %s}\n" % os.path.basename(poses_file))


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit("FAILED (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout, p.stderr))
    return p.stdout


def render(aquatof, directory, name, views, housing, seed):
    os.makedirs(directory, exist_ok=True)
    pf = os.path.join(directory, name + "_poses.txt")
    sf = os.path.join(directory, name + ".yaml")
    write_poses(pf, views)
    scene(sf, pf, housing, seed)
    out = os.path.join(directory, name)
    run([aquatof, "render", sf, "--out", out, "--force", "--threads", "2"])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("aquatof")
    ap.add_argument("out")
    ap.add_argument("--cases", type=int, default=12)
    ap.add_argument("--views", type=int, default=20)
    ap.add_argument("--air-views", type=int, default=16)
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--air-intrinsics", action="store_true")
    ap.add_argument("--no-depth", action="store_true")
    ap.add_argument("--example", action="store_true")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    os.makedirs(a.out, exist_ok=True)
    if a.example:
        a.cases, a.views = 1, 36
        example_views = poses(rng, a.views, 0.38, 0.58, 25, 20, FX * 1.33)
    air_views = example_views if a.example else poses(rng, a.air_views, 0.45, 0.75, 30, 30, FX)
    air = render(a.aquatof, a.out, "air", air_views, None, a.seed)
    prior = None
    if a.air_intrinsics:
        prior = os.path.join(a.out, "air_calib.json")
        run([a.aquatof, "calibrate", air, "--model", "pinhole", "--out", prior, "--force"])
    truth_k = json.load(open(os.path.join(air, "dataset.json")))["sensor"]["intrinsics"]
    rows = []
    for c in range(a.cases):
        h = {"gap": rng.uniform(0.002, 0.030), "thickness": rng.uniform(0.003, 0.010),
             "tilt": list(rng.uniform(-1, 1, 2) * 5.0 / math.sqrt(2)),
             "temperature": rng.uniform(5, 30)}
        if a.example:
            h = {"gap": 0.007, "thickness": 0.008, "tilt": [2.5, -1.5], "temperature": 15.0,
                 "window": True}
        views = example_views if a.example else poses(rng, a.views, 0.40, 0.58, 25, 20, FX * 1.33)
        d = os.path.join(a.out, "case%02d" % c)
        water = render(a.aquatof, d, "water", views, h, a.seed + 1 + c)
        out = os.path.join(d, "calib.json")
        cmd = [a.aquatof, "calibrate", water, "--model", "refractive", "--out", out, "--force"]
        cmd += ["--air-intrinsics", prior] if prior else ["--air", air]
        if not a.no_depth:
            cmd.append("--use-depth")
        log = run(cmd)
        with open(os.path.join(d, "calibrate.log"), "w") as fh:
            fh.write(log)
        cal = json.load(open(out))
        hs, sd = cal["housing"], cal["std"]
        true_h = json.load(open(os.path.join(water, "dataset.json")))["housing"]
        gap_err = hs["air_gap_m"] - true_h["air_gap_m"]
        n_true = np.array(true_h["normal_in_camera"])
        n_est = np.array(hs["normal_in_camera"])
        tilt_z = [(hs["tilt_rad"][i] - true_h["tilt_rad"][i]) / hs["std"]["tilt_rad"][i] for i in (0, 1)]
        ang = math.degrees(math.atan2(np.linalg.norm(np.cross(n_est, n_true)), n_est @ n_true))
        fx_err = cal["intrinsics"]["fx"] - truth_k["fx"]
        rows.append({
            "case": c, "gap_mm": 1e3 * h["gap"], "thickness_mm": 1e3 * h["thickness"],
            "tilt_x_deg": h["tilt"][0], "tilt_y_deg": h["tilt"][1], "temperature_c": h["temperature"],
            "boards": len([i for i in cal["images"] if not i["name"].startswith("air/")]),
            "gap_err_mm": 1e3 * gap_err, "gap_std_mm": 1e3 * sd["air_gap_m"],
            "z_gap": gap_err / sd["air_gap_m"],
            "normal_err_deg": ang, "normal_std_deg": sd["normal_deg"], "z_normal": ang / sd["normal_deg"],
            "z_tilt_x": tilt_z[0], "z_tilt_y": tilt_z[1],
            "fx_err_px": fx_err, "fx_std_px": sd["fx"], "z_fx": fx_err / sd["fx"],
            "rms_px": cal["rms_px"]})
        r = rows[-1]
        print("case %2d gap %5.2f mm t %4.1f mm tilt [%5.2f %5.2f] %4.1f C | gap %+.3f mm (std %.3f, z %+.2f) "
              "normal %.4f deg (std %.4f, z %.2f) fx %+.3f px (std %.3f, z %+.2f)" % (
                  c, r["gap_mm"], r["thickness_mm"], r["tilt_x_deg"], r["tilt_y_deg"], r["temperature_c"],
                  r["gap_err_mm"], r["gap_std_mm"], r["z_gap"], r["normal_err_deg"], r["normal_std_deg"],
                  r["z_normal"], r["fx_err_px"], r["fx_std_px"], r["z_fx"]), flush=True)
    with open(os.path.join(a.out, "heldout.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    zg = np.array([r["z_gap"] for r in rows])
    zn = np.array([r["z_normal"] for r in rows])
    zf = np.array([r["z_fx"] for r in rows])
    zt = np.array([r["z_tilt_x"] for r in rows] + [r["z_tilt_y"] for r in rows])
    print("\n| case | gap mm | port mm | tilt deg | T C | gap err mm (std) | z | normal err deg (std) | z | fx err px (std) | z |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %d | %.2f | %.1f | [%.2f, %.2f] | %.1f | %+.3f (%.3f) | %+.2f | %.4f (%.4f) | %.2f | %+.3f (%.3f) | %+.2f |" % (
            r["case"], r["gap_mm"], r["thickness_mm"], r["tilt_x_deg"], r["tilt_y_deg"], r["temperature_c"],
            r["gap_err_mm"], r["gap_std_mm"], r["z_gap"], r["normal_err_deg"], r["normal_std_deg"], r["z_normal"],
            r["fx_err_px"], r["fx_std_px"], r["z_fx"]))
    def stats(z):
        return "mean %+.2f, RMS %.2f, max |z| %.2f" % (z.mean(), math.sqrt((z ** 2).mean()), abs(z).max())
    print("\nz air gap: %s\nz fx: %s\nz tilt x and y: %s\nnormal angle / normal std "
          "(sqrt of a sum of 2 squared z: RMS 1 expected): RMS %.2f, max %.2f" % (
              stats(zg), stats(zf), stats(zt), math.sqrt((zn ** 2).mean()), zn.max()))


if __name__ == "__main__":
    main()
