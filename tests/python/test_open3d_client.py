"""An independent client: Open3D (Debian python3-open3d) reads a rendered in-air dataset with its
own image readers and its RGB-D odometry between two frames 3 cm apart recovers the motion in
groundtruth.txt. Skipped, with the reason printed, where Open3D is not installed.

Oracle: the synthetic truth (groundtruth.txt). The dataset is rendered --ideal in air without a
housing and with the lens distortion set to zero, so that Open3D's pinhole model is exact; the
inputs then carry only the depth PNG's 1 mm quantisation (sigma 0.29 mm per pixel) and the 8-bit
colour. A least-squares fit over the ~10^5 valid pixels would have a translation error far below
0.1 mm; what remains is Open3D's own: its coarse-to-fine pyramid (the coarsest level at 1/4
resolution, 4 px of the 512-px image ~ 5 mm at 1 m), its convergence thresholds and the pixels
that change visibility between the frames (about 2 % here). We allow 3 mm (10 % of the 3 cm
motion) and 0.3 degrees (15 % of the 2-degree turn); measured: see the test's assertion message.
"""
import json
import math
import numpy as np
import pytest

from conftest import run_cli

try:
    import open3d as o3d
except ImportError:  # pragma: no cover - depends on the machine
    o3d = None

if o3d is None:
    pytest.skip("Open3D is not installed (Debian package python3-open3d)", allow_module_level=True)

TRANSLATION_TOLERANCE_M = 0.003
ROTATION_TOLERANCE_DEG = 0.3

SCENE = """format: aquatof-scene/1
medium: {kind: air}
sensor:
  intrinsics: {k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}
objects:
  - asset: builtin:checkerboard
    pose: {translation_m: [0.0, 0.0, 1.1], rotation_deg: [0, 0, 0]}
    base_colour: [0.6, 0.6, 0.6]
  - asset: builtin:pool_wall
    pose: {translation_m: [0, 0, 1.25]}
  - asset: builtin:house
    pose: {translation_m: [-0.12, 0.02, 0.85], rotation_deg: [0, 25, 0]}
  - asset: builtin:rubiks_cube
    pose: {translation_m: [0.15, 0.05, 0.8], rotation_deg: [0, 30, 0]}
camera:
  trajectory: linear
  frames: 2
  pose: {translation_m: [0, 0, 0], rotation_deg: [0, 0, 0]}
  end_pose: {translation_m: [0.025, -0.01, 0.015], rotation_deg: [0, 2, 0]}
"""


def read_tum(path):
    poses = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            t, tx, ty, tz, qx, qy, qz, qw = map(float, line.split())
            x, y, z, w = qx, qy, qz, qw
            r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            m = np.eye(4)
            m[:3, :3] = r
            m[:3, 3] = [tx, ty, tz]
            poses.append((t, m))
    return poses


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    d = tmp_path_factory.mktemp("open3d")
    scene = d / "scene.yaml"
    scene.write_text(SCENE)
    out = d / "out"
    r = run_cli("render", scene, "--out", out, "--ideal", "--threads", 2)
    assert r.returncode == 0, r.stderr
    return out


def test_tum_lists_match_the_files(dataset):
    assoc = [l.split() for l in open(dataset / "associations.txt") if not l.startswith("#")]
    assert len(assoc) == 2
    rgb = [l.split() for l in open(dataset / "rgb.txt") if not l.startswith("#")]
    gt = read_tum(dataset / "groundtruth.txt")
    for (t_rgb, f_rgb, t_d, f_d), (t2, f2), (t3, _) in zip(assoc, rgb, gt):
        assert (dataset / f_rgb).exists() and (dataset / f_d).exists()
        assert float(t_rgb) == float(t2) == float(t_d)
        assert abs(float(t_rgb) - t3) < 1e-6
        assert f_rgb == f2


def test_open3d_rgbd_odometry_agrees_with_groundtruth(dataset):
    meta = json.load(open(dataset / "dataset.json"))
    k = meta["sensor"]["intrinsics"]
    w, h = meta["sensor"]["width"], meta["sensor"]["height"]
    intrinsic = o3d.camera.PinholeCameraIntrinsic(w, h, k["fx"], k["fy"], k["cx"], k["cy"])
    assoc = [l.split() for l in open(dataset / "associations.txt") if not l.startswith("#")]
    images = []
    for _, f_rgb, _, f_depth in assoc:
        colour = o3d.io.read_image(str(dataset / f_rgb))
        depth = o3d.io.read_image(str(dataset / f_depth))
        assert np.asarray(colour).shape == (h, w, 3)
        assert np.asarray(depth).dtype == np.uint16
        images.append(o3d.geometry.RGBDImage.create_from_color_and_depth(
            colour, depth, depth_scale=meta["depth_scale"], depth_trunc=4.0,
            convert_rgb_to_intensity=True))
    ok, target_from_source, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
        images[0], images[1], intrinsic, np.eye(4),
        o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm(),
        o3d.pipelines.odometry.OdometryOption())
    assert ok
    gt = read_tum(dataset / "groundtruth.txt")
    truth = np.linalg.inv(gt[1][1]) @ gt[0][1]  # camera1_from_camera0
    delta = np.linalg.inv(truth) @ target_from_source
    dt = np.linalg.norm(delta[:3, 3])
    dr = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(delta[:3, :3]) - 1) / 2))))
    msg = f"translation error {dt * 1e3:.3f} mm, rotation error {dr:.4f} deg"
    print(msg)
    assert dt < TRANSLATION_TOLERANCE_M, msg
    assert dr < ROTATION_TOLERANCE_DEG, msg
