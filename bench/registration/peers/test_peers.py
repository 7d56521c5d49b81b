#!/usr/bin/env python3
"""Checks of peers.py's own pieces (PCD reader, TUM, alignment, scoring), with no peer run.

    .venv/bin/python -m unittest bench/registration/peers/test_peers.py
"""
import math
import tempfile
import unittest
from pathlib import Path

import numpy as np

import sys
sys.path.insert(0, str(Path(__file__).resolve().parent))
import peers  # noqa: E402


def pose(x, y, z, yaw_deg, roll_deg=0.0):
    a, r = math.radians(yaw_deg), math.radians(roll_deg)
    rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    T = np.eye(4)
    T[:3, :3] = rz @ rx
    T[:3, 3] = (x, y, z)
    return T


class PeersPieces(unittest.TestCase):
    def test_binary_pcd_with_nan_and_extra_fields(self):
        rec = np.zeros(4, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4"),
                                 ("rgb", "<f4"), ("weight", "<f4")])
        rec["x"] = [1, 2, np.nan, 4]
        rec["y"] = [5, 6, 7, 8]
        rec["z"] = [9, 10, 11, 12]
        header = ("# .PCD v0.7\n# lasercam grid 2 2\nVERSION 0.7\nFIELDS x y z intensity rgb weight\n"
                  "SIZE 4 4 4 4 4 4\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\nWIDTH 4\nHEIGHT 1\n"
                  "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary\n")
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "a.pcd"
            p.write_bytes(header.encode() + rec.tobytes())
            xyz = peers.read_cloud_xyz(p)
            self.assertEqual(xyz.shape, (3, 3))
            np.testing.assert_allclose(xyz[:, 0], [1, 2, 4])
            p.write_bytes(header.encode() + rec.tobytes()[:-4])
            with self.assertRaises(peers.InputError):
                peers.read_pcd(p)

    def test_quaternion_round_trip(self):
        for T in (pose(0, 0, 0, 0), pose(1, 2, 3, 170, 30), pose(0, 0, 0, -179.9, 89)):
            q = peers.matrix_to_quat(T[:3, :3])
            np.testing.assert_allclose(peers.quat_to_matrix(*q), T[:3, :3], atol=1e-9)

    def test_rigid_alignment_recovers_a_motion(self):
        rng = np.random.default_rng(3)
        src = rng.normal(size=(50, 3))
        M = pose(0.5, -2.0, 1.0, 40, 10)
        dst = src @ M[:3, :3].T + M[:3, 3]
        r, t = peers.rigid_alignment(src, dst)
        np.testing.assert_allclose(r, M[:3, :3], atol=1e-9)
        np.testing.assert_allclose(t, M[:3, 3], atol=1e-9)

    def test_score(self):
        truth = [(10.0 + 2 * k, pose(2 * k, 0.1 * k, 0, 5 * k)) for k in range(6)]
        same = peers.score(truth, truth, 0.5)
        self.assertAlmostEqual(same["ate_rmse_m"], 0.0, places=9)
        self.assertAlmostEqual(same["worst_pair_deg"], 0.0, places=5)
        # Another frame (any first pose) and times 0.1 s off: still a perfect match.
        F = pose(5, 5, 1, 30)
        moved = [(t + 0.1, F @ T) for t, T in truth]
        self.assertAlmostEqual(peers.score(moved, truth, 0.5)["ate_rmse_m"], 0.0, places=9)
        # One step 0.3 m too long along x: that pair errs 0.3 m, and the poses after it too.
        bad = [truth[0], truth[1], truth[2]]
        step = np.linalg.inv(truth[2][1]) @ truth[3][1]
        step[:3, 3] += step[:3, :3] @ np.array([0.3, 0, 0])
        bad.append((truth[3][0], bad[-1][1] @ step))
        for k in (4, 5):
            bad.append((truth[k][0], bad[-1][1] @ np.linalg.inv(truth[k - 1][1]) @ truth[k][1]))
        s = peers.score(bad, truth, 0.5)
        self.assertAlmostEqual(s["worst_pair_m"], 0.3, places=9)
        self.assertEqual(s["worst_pair_index"], 3)
        self.assertEqual(s["pairs_over_10cm_or_1deg"], 1)
        self.assertLess(s["ate_aligned_rmse_m"], s["ate_rmse_m"])
        # Poses with no true pose near in time are left out, and said so.
        far = peers.score([(100.0, np.eye(4))], truth, 0.5)
        self.assertIn("error", far)


if __name__ == "__main__":
    unittest.main()
