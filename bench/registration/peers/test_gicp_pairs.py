#!/usr/bin/env python3
"""Checks of gicp_pairs.py: a known motion recovered through the manifest and its output
line, and every malformed input refused with exit 3 naming the file.

    .venv/bin/python -m unittest bench/registration/peers/test_gicp_pairs.py
"""
import contextlib
import io
import math
import sys
import tempfile
import unittest
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gicp_pairs  # noqa: E402


def box_room(rng):
    """Points on the six faces of a 6 x 4 x 3 m room, 1 mm noise."""
    faces = []
    for axis, size in ((0, 6.0), (1, 4.0), (2, 3.0)):
        for value in (0.0, size):
            p = rng.uniform([0, 0, 0], [6.0, 4.0, 3.0], size=(4000, 3))
            p[:, axis] = value
            faces.append(p)
    return np.vstack(faces) + rng.normal(scale=0.001, size=(24000, 3))


class GicpPairs(unittest.TestCase):
    def run_main(self, argv):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = gicp_pairs.main(argv)
        return rc, out.getvalue(), err.getvalue()

    def test_known_motion_through_the_manifest(self):
        rng = np.random.default_rng(1)
        target = box_room(rng)
        a = math.radians(4.0)
        R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        t = np.array([0.15, -0.1, 0.02])
        # source = T^-1 target: then T_target_source = (R, t).
        source = (target - t) @ R
        with tempfile.TemporaryDirectory() as d:
            d = Path(d)
            source.astype("<f4").tofile(d / "s.f32")
            target.astype("<f4").tofile(d / "t.f32")
            (d / "m.txt").write_text("room s.f32 t.f32\n")
            for down in ("0.1", "0"):
                rc, out, err = self.run_main([str(d / "m.txt"), "--threads", "1", "--repeat", "2",
                                              "--downsampling", down])
                self.assertEqual(rc, 0, err)
                lines = [l for l in out.splitlines() if not l.startswith("#")]
                self.assertEqual(len(lines), 1)
                w = lines[0].split()
                self.assertEqual(w[0], "room")
                self.assertEqual(len(w[4].split(",")), 2)  # two timed runs
                self.assertEqual(len(w[5].split(",")), 2)
                T = np.array([float(x) for x in w[6:]]).reshape(4, 4)
                np.testing.assert_allclose(T[:3, :3], R, atol=2e-3)
                np.testing.assert_allclose(T[:3, 3], t, atol=5e-3)
                if down == "0":
                    self.assertEqual(int(w[3]), len(source))

    def test_malformed_inputs_exit_3_naming_the_file(self):
        with tempfile.TemporaryDirectory() as d:
            d = Path(d)
            np.zeros((10, 3), "<f4").tofile(d / "ok.f32")
            (d / "cut.f32").write_bytes(b"\0" * 13)
            nan = np.zeros((10, 3), "<f4")
            nan[3, 1] = np.nan
            nan.tofile(d / "nan.f32")
            cases = {"cut.f32": "not a whole number", "nan.f32": "non-finite",
                     "missing.f32": "cannot read"}
            for bad, why in cases.items():
                (d / "m.txt").write_text(f"p {bad} ok.f32\n")
                rc, _, err = self.run_main([str(d / "m.txt"), "--threads", "1"])
                self.assertEqual(rc, 3, bad)
                self.assertIn(bad, err)
                self.assertIn(why, err)
            (d / "m.txt").write_text("p ok.f32\n")
            rc, _, err = self.run_main([str(d / "m.txt"), "--threads", "1"])
            self.assertEqual(rc, 3)
            self.assertIn("m.txt:1", err)
            rc, _, _ = self.run_main([str(d / "m.txt"), "--threads", "0"])
            self.assertEqual(rc, 2)


if __name__ == "__main__":
    unittest.main()
