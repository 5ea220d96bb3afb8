#!/usr/bin/python3
"""Open3D 0.16 (Debian's python3-open3d) as the peer of aquatof's fusion: TSDF integration and
ICP on the same frames, timed per frame. Run by build/bench/recon_bench (or by hand):

    /usr/bin/python3 bench/open3d_peer.py DATASET [--frames N]

Prints one JSON object: milliseconds per frame for TSDF integration (the tensor VoxelBlockGrid,
8^3 blocks of 2.6 mm voxels, aquatof's defaults; the legacy ScalableTSDFVolume is ~40x slower
here) and for projective
point-to-plane ICP between consecutive frames (o3d.pipelines.registration, clouds of every 4th
pixel in both directions, normals from 30 neighbours; the normal estimation is timed apart).
(The tensor API's projective odometry would be the closer peer, but Debian's CPU build lacks its
bilateral filter: "FilterBilateral with data type Float32 on device CPU:0 is not implemented".) Depth is the dataset's reported Z
with its pinhole intrinsics (a peer of the `raw` pipeline's fusion work, not of its accuracy).
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import open3d as o3d
from PIL import Image


def main():
    p = argparse.ArgumentParser()
    p.add_argument("dataset")
    p.add_argument("--frames", type=int, default=20)
    a = p.parse_args()
    meta = json.load(open(os.path.join(a.dataset, "dataset.json")))
    k = meta["sensor"]["intrinsics"]
    w, h = meta["sensor"]["width"], meta["sensor"]["height"]
    scale = float(meta["depth_scale"])
    frames = meta["frames"][: a.frames]
    depths = [np.array(Image.open(os.path.join(a.dataset, f["depth"]))).astype(np.uint16) for f in frames]

    # TSDF integration: the tensor VoxelBlockGrid (8^3 blocks, 2.6 mm voxels: aquatof's
    # defaults), CPU, ground-truth poses; block allocation and integration both timed.
    dev = o3d.core.Device("CPU:0")
    vbg = o3d.t.geometry.VoxelBlockGrid(
        attr_names=("tsdf", "weight"), attr_dtypes=(o3d.core.float32, o3d.core.float32),
        attr_channels=((1), (1)), voxel_size=1.0 / 384.0, block_resolution=8,
        block_count=60000, device=dev)
    k_t = o3d.core.Tensor([[k["fx"], 0, k["cx"]], [0, k["fy"], k["cy"]], [0, 0, 1]],
                          dtype=o3d.core.float64)
    t_int = 0.0
    for f, d in zip(frames, depths):
        depth = o3d.t.geometry.Image(o3d.core.Tensor(d)).to(dev)
        q = f["world_from_camera"]["rotation_xyzw"]
        t = f["world_from_camera"]["translation_m"]
        wfc = np.eye(4)
        wfc[:3, :3] = o3d.geometry.get_rotation_matrix_from_quaternion([q[3], q[0], q[1], q[2]])
        wfc[:3, 3] = t
        extrinsic = o3d.core.Tensor(np.linalg.inv(wfc))
        t0 = time.perf_counter()
        blocks = vbg.compute_unique_block_coordinates(depth, k_t, extrinsic, scale, 4.5)
        vbg.integrate(blocks, depth, k_t, extrinsic, scale, 4.5)
        t_int += time.perf_counter() - t0

    # Classic point-to-plane ICP (legacy API), consecutive frames, 4x4 subsampled clouds.
    t_icp = 0.0
    t_normals = 0.0
    clouds = []
    for d in depths:
        img = o3d.geometry.Image(np.ascontiguousarray(d[::4, ::4]))
        sub = o3d.camera.PinholeCameraIntrinsic(w // 4, h // 4, k["fx"] / 4, k["fy"] / 4, k["cx"] / 4, k["cy"] / 4)
        pc = o3d.geometry.PointCloud.create_from_depth_image(img, sub, depth_scale=scale, depth_trunc=4.5)
        t0 = time.perf_counter()
        pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.02, max_nn=30))
        t_normals += time.perf_counter() - t0
        clouds.append(pc)
    for i in range(1, len(clouds)):
        t0 = time.perf_counter()
        o3d.pipelines.registration.registration_icp(
            clouds[i], clouds[i - 1], 0.05, np.eye(4),
            o3d.pipelines.registration.TransformationEstimationPointToPlane(),
            o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=19))
        t_icp += time.perf_counter() - t0

    print(json.dumps({
        "open3d_version": o3d.__version__,
        "frames": len(frames),
        "integrate_ms_per_frame": 1e3 * t_int / len(frames),
        "icp_point_to_plane_ms_per_frame": 1e3 * t_icp / max(1, len(clouds) - 1),
        "icp_normals_ms_per_frame": 1e3 * t_normals / len(clouds),
    }))


if __name__ == "__main__":
    sys.exit(main())
