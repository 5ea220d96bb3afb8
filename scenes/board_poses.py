#!/usr/bin/env python3
"""Board poses for the calibration scenes board_air.yaml and board_water.yaml.

usage: board_poses.py air|water > board_MEDIUM_poses.txt

Writes a TUM trajectory (timestamp tx ty tz qx qy qz qw, world_from_camera) for
builtin:checkerboard at the world origin: one frame per view. The views constrain a pinhole +
Brown-Conrady fit: the board is moved to every cell of a 3 x 3 grid over the image at two
distances, tilted by 20-35 degrees about varying axes, so that its corners reach the image
corners (where k2, k3 and the tangential terms act) and its normals spread (which separates
the focal length from the distance). Each board is shifted as far towards its cell as keeps
the whole board, with its white margin, MARGIN_PX inside the image, judged with the Kinect
v2's nominal pinhole (fx 365.4 px) scaled by the water's index for the under-water set.
"""
import math
import sys

WIDTH, HEIGHT, FX, CX, CY = 512, 424, 365.4, 260.4, 205.1
HALF_X, HALF_Y = 0.135, 0.150  # builtin:checkerboard with its margin: 9 x 10 squares of 30 mm
MARGIN_PX = {"air": 6, "water": 16}
N = {"air": 1.0, "water": 1.33}
# Per view: the target cell (-1, 0, 1 in x and y), the distance (m) and the tilt (deg) about
# x, y, z (R = Rz Ry Rx, camera_from_board).
VIEWS = {
    "air": [
        (-1, -1, 0.42, 25, -25, 5), (0, -1, 0.45, 30, 0, -5), (1, -1, 0.42, 25, 25, 0),
        (-1, 0, 0.45, 0, -30, 0), (0, 0, 0.40, 20, 20, 10), (1, 0, 0.45, 0, 30, 0),
        (-1, 1, 0.42, -25, -25, 0), (0, 1, 0.45, -30, 0, 5), (1, 1, 0.42, -25, 25, -5),
        (-1, -1, 0.60, -20, 20, 0), (0, -1, 0.62, -20, 15, 10), (1, -1, 0.60, -20, -20, 0),
        (-1, 0, 0.62, 20, 25, -10), (0, 0, 0.65, -15, -30, 0), (1, 0, 0.62, 20, -25, 10),
        (-1, 1, 0.60, 20, 20, 0), (0, 1, 0.62, 20, -15, -10), (1, 1, 0.60, 20, -20, 0),
    ],
    "water": [
        (-1, -1, 0.50, 25, -25, 5), (0, -1, 0.52, 30, 0, -5), (1, -1, 0.50, 25, 25, 0),
        (-1, 0, 0.52, 0, -30, 0), (0, 0, 0.48, 20, 20, 10), (1, 0, 0.52, 0, 30, 0),
        (-1, 1, 0.50, -25, -25, 0), (0, 1, 0.52, -30, 0, 5), (1, 1, 0.50, -25, 25, -5),
        (-1, -1, 0.56, -20, 20, 0), (0, -1, 0.57, -20, 15, 10), (1, -1, 0.56, -20, -20, 0),
        (-1, 0, 0.57, 20, 25, -10), (0, 0, 0.58, -15, -30, 0), (1, 0, 0.57, 20, -25, 10),
        (-1, 1, 0.56, 20, 20, 0), (0, 1, 0.57, 20, -15, -10), (1, 1, 0.56, 20, -20, 0),
    ],
}


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def rotation(rx, ry, rz):
    rx, ry, rz = (math.radians(a) for a in (rx, ry, rz))
    c, s = math.cos, math.sin
    mx = [[1, 0, 0], [0, c(rx), -s(rx)], [0, s(rx), c(rx)]]
    my = [[c(ry), 0, s(ry)], [0, 1, 0], [-s(ry), 0, c(ry)]]
    mz = [[c(rz), -s(rz), 0], [s(rz), c(rz), 0], [0, 0, 1]]
    return matmul(mz, matmul(my, mx))


def quaternion(m):
    w = math.sqrt(max(0.0, 1 + m[0][0] + m[1][1] + m[2][2])) / 2
    return ((m[2][1] - m[1][2]) / (4 * w), (m[0][2] - m[2][0]) / (4 * w),
            (m[1][0] - m[0][1]) / (4 * w), w)


def inside(r, t, f, margin):
    """Whether the board's four outer corners project MARGIN_PX inside the image."""
    for sx in (-1, 1):
        for sy in (-1, 1):
            p = [r[i][0] * sx * HALF_X + r[i][1] * sy * HALF_Y + t[i] for i in range(3)]
            if p[2] <= 0:
                return False
            u, v = CX + f * p[0] / p[2], CY + f * p[1] / p[2]
            if not (margin <= u <= WIDTH - 1 - margin and
                    margin <= v <= HEIGHT - 1 - margin):
                return False
    return True


def main():
    if len(sys.argv) != 2 or sys.argv[1] not in VIEWS:
        sys.exit("usage: board_poses.py air|water")
    medium = sys.argv[1]
    f = FX * N[medium]
    for i, (ax, ay, z, rx, ry, rz) in enumerate(VIEWS[medium]):
        r = rotation(rx, ry, rz)
        # The furthest shift towards the cell (a fraction of the half field at distance z)
        # that keeps the board inside the image.
        half_x, half_y = z * (WIDTH / 2) / f, z * (HEIGHT / 2) / f
        best = [0.0, 0.0, z]
        for k in range(101):
            s = k / 100
            t = [ax * s * half_x, ay * s * half_y, z]
            if inside(r, t, f, MARGIN_PX[medium]):
                best = t
        if not inside(r, best, f, MARGIN_PX[medium]):
            sys.exit("view %d does not fit the image at %.2f m" % (i, z))
        # world_from_camera = inverse(camera_from_board), the board at the world origin.
        rt = [[r[j][i] for j in range(3)] for i in range(3)]
        tw = [-sum(rt[i][j] * best[j] for j in range(3)) for i in range(3)]
        q = quaternion(rt)
        print(i, *("%.9f" % x for x in tw + list(q)))


if __name__ == "__main__":
    main()
