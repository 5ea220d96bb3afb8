"""An independent client: Open3D (Debian python3-open3d) reads a rendered in-air dataset with its
own image readers (rgb/, depth/ through associations.txt, intrinsics from dataset.json) and
recovers the motion between two frames 3 cm and 2 degrees apart that groundtruth.txt records.
Skipped, reported by ctest as skipped, where Open3D is not installed.

Oracle: the synthetic truth (groundtruth.txt). The dataset is rendered --ideal in air without a
housing and with zero lens distortion, so that Open3D's pinhole model is exact; the inputs then
carry only the depth PNG's 1 mm quantisation (sigma 0.29 mm per pixel) and the 8-bit colour.
- Point-to-plane ICP on Open3D's own point clouds of the two depth images: a least-squares fit
  over ~10^5 points with 0.29 mm noise has a translation error of order 0.29 mm / sqrt(10^5)
  times the conditioning (< 100 for this scene): below 0.1 mm. Bound 0.5 mm and 0.05 degrees.
- Open3D's RGB-D odometry (its hybrid photometric + geometric term, default options): its
  estimate is limited by Open3D's own method (coarse-to-fine on a 3-level pyramid, intensity
  only, the translation/rotation ambiguity of a mostly fronto-parallel scene), not by the input:
  at the ground-truth motion the colour of frame 0 warped into frame 1 has a median residual of
  0 DN. Measured on this scene: 3.8 mm and 0.37 degrees; the bound is twice that, 8 mm and
  0.75 degrees, and a registration error (colour not where its depth is) or a mirrored or
  inverted pose would exceed it many times.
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

ICP_TRANSLATION_TOLERANCE_M = 0.0005
ICP_ROTATION_TOLERANCE_DEG = 0.05
ODOMETRY_TRANSLATION_TOLERANCE_M = 0.008
ODOMETRY_ROTATION_TOLERANCE_DEG = 0.75

SCENE = """format: aquatof-scene/1
medium: {kind: air}
sensor:
  intrinsics: {k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}
objects:
  - asset: builtin:basketball
    pose: {translation_m: [0.02, -0.15, 1.0]}
  - asset: builtin:coffee_mug
    pose: {translation_m: [0.25, -0.05, 0.95], rotation_deg: [0, 40, 0]}
  - asset: builtin:pool_wall
    pose: {translation_m: [0, 0, 1.25]}
    base_colour: [0.5, 0.5, 0.5]
  - asset: builtin:table_plant
    pose: {translation_m: [-0.3, 0.0, 0.7]}
  - asset: builtin:house
    pose: {translation_m: [-0.12, 0.02, 0.85], rotation_deg: [0, 25, 0]}
  - asset: builtin:rubiks_cube
    pose: {translation_m: [0.15, 0.05, 0.8], rotation_deg: [0, 30, 0]}
colour: {lamp: {intensity: [0, 0, 0]}}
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


def errors(truth, estimate):
    """Translation (m) and rotation (degrees) of truth^-1 estimate."""
    delta = np.linalg.inv(truth) @ estimate
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(delta[:3, :3]) - 1) / 2))))
    return np.linalg.norm(delta[:3, 3]), angle


def test_open3d_recovers_the_motion(dataset):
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
    gt = read_tum(dataset / "groundtruth.txt")
    truth = np.linalg.inv(gt[1][1]) @ gt[0][1]  # camera1_from_camera0: Open3D's target_from_source

    clouds = [o3d.geometry.PointCloud.create_from_rgbd_image(i, intrinsic) for i in images]
    clouds[1].estimate_normals()
    icp = o3d.pipelines.registration.registration_icp(
        clouds[0], clouds[1], 0.02, np.eye(4),
        o3d.pipelines.registration.TransformationEstimationPointToPlane(),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=100))
    dt, dr = errors(truth, icp.transformation)
    msg = f"ICP: translation error {dt * 1e3:.3f} mm, rotation error {dr:.4f} deg"
    print(msg)
    assert dt < ICP_TRANSLATION_TOLERANCE_M, msg
    assert dr < ICP_ROTATION_TOLERANCE_DEG, msg

    ok, target_from_source, _ = o3d.pipelines.odometry.compute_rgbd_odometry(
        images[0], images[1], intrinsic, np.eye(4),
        o3d.pipelines.odometry.RGBDOdometryJacobianFromHybridTerm(),
        o3d.pipelines.odometry.OdometryOption())
    assert ok
    dt, dr = errors(truth, target_from_source)
    msg = f"RGB-D odometry: translation error {dt * 1e3:.3f} mm, rotation error {dr:.4f} deg"
    print(msg)
    assert dt < ODOMETRY_TRANSLATION_TOLERANCE_M, msg
    assert dr < ODOMETRY_ROTATION_TOLERANCE_DEG, msg
