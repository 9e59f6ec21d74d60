#!/usr/bin/python3
"""Trajectories for the loop-closure measurements (docs/benchmarks.md, "Loop closure"), as TUM
files at 200 Hz for `supervins sim --trajectory`:

  circle: two laps of a circle (radius 1.6 m, one lap per 20.5 s, 0.49 m/s), the camera looking
          outward at the walls: every place is seen again from the same viewpoint a lap later.
  lap:    the same circle with the vertical oscillation locked to the lap (4 per lap), so that
          the motion repeats exactly every 20.5 s: the source of the long looping sequence
          (bench/loop/tile_laps.py, docs/benchmarks.md "A 30-minute looping run").
  line:   a straight flight at 0.5 m/s along the camera's horizontal viewing direction: no place
          is ever seen again.

Both take their base orientation from EuRoC V1_01's first ground-truth pose (camera cam0 about
22 deg below the horizon, EuRoC's camera-IMU extrinsics) and add a gentle vertical (and, for the
line, lateral and yaw) oscillation so that the IMU is excited.

    /usr/bin/python3 bench/loop/loop_trajectories.py circle circle.tum 31
    /usr/bin/python3 bench/loop/loop_trajectories.py line line.tum 14
    /usr/bin/python3 bench/loop/loop_trajectories.py lap lap.tum 22
"""
import sys

import numpy as np

# V1_01's first ground-truth orientation (w, x, y, z) and EuRoC's cam0 rotation in the body frame.
Q0 = (0.069433, -0.824237, -0.106942, -0.551702)
R_BC = np.array([[0.0148655429818, -0.999880929698, 0.00414029679422],
                 [0.999557249008, 0.0149672133247, 0.025715529948],
                 [-0.0257744366974, 0.00375618835797, 0.999660727178]])


def quat_to_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_to_quat(R):
    """(x, y, z, w), Shepperd's method: divide by the largest component (stable for any R)."""
    tr = np.trace(R)
    k = int(np.argmax([tr, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        w = np.sqrt(1 + tr) / 2
        x, y, z = (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)
    elif k == 1:
        x = np.sqrt(1 + 2 * R[0, 0] - tr) / 2
        w, y, z = (R[2, 1] - R[1, 2]) / (4 * x), (R[0, 1] + R[1, 0]) / (4 * x), (R[0, 2] + R[2, 0]) / (4 * x)
    elif k == 2:
        y = np.sqrt(1 + 2 * R[1, 1] - tr) / 2
        w, x, z = (R[0, 2] - R[2, 0]) / (4 * y), (R[0, 1] + R[1, 0]) / (4 * y), (R[1, 2] + R[2, 1]) / (4 * y)
    else:
        z = np.sqrt(1 + 2 * R[2, 2] - tr) / 2
        w, x, y = (R[1, 0] - R[0, 1]) / (4 * z), (R[0, 2] + R[2, 0]) / (4 * z), (R[1, 2] + R[2, 1]) / (4 * z)
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def yaw(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("circle", "lap", "line"):
        sys.exit(__doc__)
    kind, out_path, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
    R0 = quat_to_matrix(*Q0)
    view = (R0 @ R_BC)[:, 2]
    view_azimuth = np.arctan2(view[1], view[0])
    forward = np.array([np.cos(view_azimuth), np.sin(view_azimuth), 0.0])
    lateral = np.array([-forward[1], forward[0], 0.0])
    radius, period = 1.6, 20.5
    previous = None
    with open(out_path, "w") as out:
        for i in range(int(duration * 200) + 1):
            t = i / 200.0
            if kind in ("circle", "lap"):
                angle = 2 * np.pi * t / period
                # lap: 4 vertical periods per lap (1.23 rad/s, close to circle's 1.1) so that
                # position, velocity and acceleration all repeat after exactly one lap
                bob = 0.1 * (np.sin(1.1 * t) if kind == "circle" else np.sin(4 * angle))
                p = np.array([radius * np.cos(angle), radius * np.sin(angle), 1.2 + bob])
                R = yaw(angle - view_azimuth) @ R0  # the camera looks along the radius, outward
            else:
                p = (np.array([0, 0, 1.2]) + forward * 0.5 * t + lateral * 0.25 * np.sin(0.9 * t) +
                     np.array([0, 0, 0.12 * np.sin(1.4 * t)]))
                R = yaw(0.08 * np.sin(0.6 * t)) @ R0
            q = matrix_to_quat(R)
            if previous is not None and q @ previous < 0:
                q = -q  # one continuous quaternion path for the simulator's spline
            previous = q
            out.write("%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n" % (1.6e9 + t, *p, *q))


if __name__ == "__main__":
    main()
