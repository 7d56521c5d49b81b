#!/usr/bin/env python3
"""Checks of bench/figures_table.py on captured benchmark output (no benchmark is run).

    python3 -m unittest -v bench/test_figures_table.py     (ctest: bench_figures_table)

The outputs below are lines the benchmarks printed on 2026-12-17 (bench/figures' first run),
cut to what the parser reads; a benchmark that changes a line's format fails here. (The
summary's ATE lines carry the aligned ATE since 2026-12-25: those two figures are made up.)
"""
import sys
import tempfile
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import figures_table  # noqa: E402

SUMMARY = """\
  messages recorded:      2934 in W/record-calibration-room/lasercam.lcmlog
  rig calibration:        encoder offset 0.440 deg, backlash 0.073 deg, mount moved 0.50 mm / 0.286 deg; planes' RMS 9.89 -> 9.30 mm; 5 held
  rig vs simulator truth: about the axis 0.449 -> 0.010 deg, across 0.391 -> 0.302 deg, backlash -0.100 -> -0.027 deg, translation 3.58 -> 4.17 mm (nominal -> calibrated)
  calibration error:      0.64 cm, 0.049 deg, the camera against the laser (on the arm 0.67 cm, 0.349 deg; vs simulator truth), held-out 0.93 px
  trajectory error:       ATE 5.94 cm (aligned 0.83 cm), worst pair 1.67 cm / 0.250 deg
  with the nominal rig:   calibration 0.26 cm, 0.176 deg (on the arm 0.69 cm, 0.347 deg), held-out 1.37 px; ATE 10.81 cm (aligned 2.91 cm), worst pair 2.70 cm / 0.187 deg
  points in the map:      447121 (313615 coloured)
  pose graph:             17 poses, 9 loop closures, 6 edges rejected, 3 poses flagged
"""


def fusion_out(ratio1, ratio2, voxel_ratio, ok=True):
    return f"""\
map: 1200000 points, radius 0.050 m, 2 threads, best of 3
lasercam sorted grid, 2 threads: 0.411 s; 1 thread: 0.401 s (grid build included), mean 33.5 neighbours
PCL KdTreeFLANN::radiusSearch, 2 threads: 10.507 s; 1 thread: 10.426 s (tree build included: best 0.588 s / 0.636 s)
ratio at equal threads: {ratio2}x faster than PCL on 2 threads each, {ratio1}x on 1 thread each
ratio ours on 2 threads / PCL on 1 thread: 25.4x
agreement: neighbour counts differ at 0 points, colours differ by > 0.01 at 0 points, max difference 1.37e-04; 2 points
voxels (V = 0.050 m): lasercam 215928 voxels in 0.043 s on 1 thread, 0.050 s on 2; pcl::VoxelGrid (1 thread) 215928 in 0.107 s (ratio at 1 thread {voxel_ratio}x, ours on 2 threads 2.1x); matched 215928, centroids differ at 0, colours at 0
memcpy of 256 MiB (best of 3): 21.34 GB/s read+written on 1 thread, 12.55 GB/s on 2
{"OK: outputs agree" if ok else "FAIL: outputs disagree"}
"""


SWEEPS = """\
sweep: 300 scans x 361 beams; Mpoints per CPU-second of one core (wall in brackets)
baseline (binary search, angle-axis per beam)     {b:5.2f} (  4.43) Mpoints/s  108300 points  1.00x baseline
assemble_sweep (per-beam tilt, mixed filter)     14.97 ( 14.62) Mpoints/s  108017 points  {r:.2f}x baseline
"""

DAEMON = """\
full: lasercamd streaming at 500000 baud for 20.0 s: 751 scans published in the window (37.58 per s; 809 in all, bring-up included)
  CPU 0.268 s = 1.340 % of one core; 0.357 CPU s per 1000 scans; 247.8 context switches/s, 192.8 of them wake-ups (voluntary); peak RSS 5.6 MB
sick-only: lasercamd streaming at 500000 baud for 20.0 s: 750 scans published in the window (37.48 per s; 809 in all, bring-up included)
  CPU 0.111 s = 0.557 % of one core; 0.149 CPU s per 1000 scans; 78.3 context switches/s, 61.2 of them wake-ups (voluntary); peak RSS 5.3 MB
idle: baseline (same daemon, no devices, poll loop) for 20.0 s:
  CPU 0.004 s = 0.021 % of one core; 2.0 context switches/s, 1.5 of them wake-ups (voluntary); peak RSS 5.3 MB
"""

REGISTRATION = """\
pair                 block   method        points   ms_min   ms_med   ms_max   cpu_ms    err_m  err_deg overlap  rmse_m
synth80k_0.3m_3deg   full/1t planes+icp     80503     47.4     {ours:5.1f}     54.5     48.8   0.0020   0.0206   0.996  0.0244
synth80k_0.3m_3deg   full/1t small_gicp     80503    199.5    204.3    231.7    203.8   0.0007   0.0077   0.996  0.0244
synth80k_0.3m_3deg   full/1t pcl_gicp       80503    676.0    676.0    676.0    672.5   0.0008   0.0082   0.996  0.0244
"""

MAP = """\
recorded in 41 s (offline: faster than the robot)
run 1: 100 sweeps, recording 412.3 s, map 201.5 s (0.49 of the recording), peak memory 812 MB (GNU time 830 MB), exit 0 (0 poses flagged), ATE 12.3 cm over 100 poses (first-pose frame, no alignment)
  stages, wall (CPU) s: read 1.0 (1.0)
  CPU 350.2 s in all, 1.74 cores busy on average; load average before 2.1, after 3.0
  aims: within the recording time met; within 2 GB met
run 2: 100 sweeps, recording 412.3 s, map 430.5 s (1.04 of the recording), peak memory 812 MB (GNU time 829 MB), exit 6 (2 poses flagged), ATE 14.1 cm over 100 poses (first-pose frame, no alignment)
  CPU 360.0 s in all, 0.84 cores busy on average; load average before 2.1, after 3.0
  aims: within the recording time NOT MET; within 2 GB met
"""

DOC = "# Figures\n\nThe intro,\nin two lines.\n\n## Fuzzing\n\nhand-written\n"


class Table(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = Path(self.tmp.name)
        self.doc = self.root / "figures.md"
        self.doc.write_text(DOC)

    def tearDown(self):
        self.tmp.cleanup()

    def group(self, name, outputs, statuses=None, not_run=None):
        """A work folder as bench/figures leaves it: meta and run outputs."""
        d = self.root / "work" / name
        d.mkdir(parents=True)
        lines = ["started=2026-12-17T12:00:00Z", "commit=abc1234", "load_before=1.0 1.0 1.0",
                 f"command=bench {name}"]
        if not_run:
            lines = ["started=2026-12-17T12:00:00Z", "commit=abc1234", f"not_run={not_run}"]
        for i, text in enumerate(outputs, 1):
            (d / f"run{i}.out").write_text(text)
            if (statuses or [0] * len(outputs))[i - 1] != 0:
                (d / f"run{i}.err").write_text("progress\nneeds root (ip netns)\n")
            lines.append(f"run={i} {(statuses or [0] * len(outputs))[i - 1]} 10.0 1.0 1.0 1.0")
        lines += ["load_after=2.0 2.0 2.0", "finished=2026-12-17T12:01:00Z"]
        (d / "meta").write_text("\n".join(lines) + "\n")
        return d

    def write(self, groups, runs=3):
        rc = figures_table.main(["--src", str(HERE.parent), "--work", str(self.root / "work"),
                                 "--out", str(self.doc), "--build", "/b", "--runs", str(runs),
                                 "--groups", ",".join(groups)])
        self.assertEqual(rc, 0)
        return self.doc.read_text()

    def row(self, text, figure):
        for line in text.splitlines():
            if line.startswith(f"| {figure} |"):
                return [c.strip() for c in line.strip("|").split("|")]
        self.fail(f"no row '{figure}' in:\n{text}")

    def test_fusion_min_median_max_over_runs_and_agreement(self):
        self.group("fusion", [fusion_out("26.0", "25.6", "2.4"), fusion_out("36.9", "41.4", "4.7"),
                              fusion_out("25.9", "25.6", "1.8", ok=False)], statuses=[0, 0, 1])
        t = self.write(["fusion"])
        self.assertEqual(self.row(t, "ratio PCL / lasercam fusion, 1 thread each")[2:6],
                         ["3", "25.9", "26.0", "36.9"])
        self.assertEqual(self.row(t, "ratio pcl::VoxelGrid / lasercam voxels, 1 thread each")[2:6],
                         ["3", "1.8", "2.4", "4.7"])
        self.assertIn("Outputs agreed (the benchmark's `OK: outputs agree`, exit 0) in 2 of 3 runs", t)
        self.assertIn("run 3: outputs did NOT agree", t)

    def test_demo_summary(self):
        d = self.group("demo", [""])
        (d / "run1").mkdir()
        (d / "run1" / "summary.txt").write_text(SUMMARY)
        (d / "run1" / "times").write_text("recording_s=80\ntotal_s=388\n")
        t = self.write(["demo"], runs=1)
        self.assertEqual(self.row(t, "corridor ATE, calibrated rig")[1:6], ["cm", "1", "5.94", "5.94", "5.94"])
        self.assertEqual(self.row(t, "corridor ATE, nominal rig")[4], "10.81")
        self.assertEqual(self.row(t, "corridor ATE after rigid alignment, calibrated rig")[4], "0.83")
        self.assertEqual(self.row(t, "corridor ATE after rigid alignment, nominal rig")[4], "2.91")
        self.assertEqual(self.row(t, "corridor worst pair, calibrated rig")[4], "1.67")
        self.assertEqual(self.row(t, "held-out reprojection, calibrated rig")[4], "0.93")
        self.assertEqual(self.row(t, "held-out reprojection, nominal rig")[4], "1.37")
        self.assertEqual(self.row(t, "camera vs laser, calibrated rig: rotation")[4], "0.049")
        self.assertEqual(self.row(t, "rig: backlash vs truth, calibrated")[4], "0.027")  # |-0.027|
        self.assertEqual(self.row(t, "rig: about the tilt axis vs truth, calibrated")[4], "0.010")
        self.assertEqual(self.row(t, "demo: recording and processing, wall")[4], "388")

    def test_a_run_that_printed_nothing_gives_no_value(self):
        self.group("sweeps", ["segfault\n"], statuses=[139])
        t = self.write(["sweeps"], runs=1)
        self.assertIn("**No figures: no run printed one (the notes say why).**", t)
        self.assertNotIn("Mpoints/s", t)
        self.assertIn("run 1: exit 139, no result lines", t)

    def test_a_figure_missing_from_one_run_counts_the_others(self):
        self.group("daemon", [DAEMON, DAEMON.replace("1.340 %", "1.100 %"), "needs root\n"],
                   statuses=[0, 0, 1])
        t = self.write(["daemon"], runs=3)
        self.assertEqual(self.row(t, "full: CPU")[2:6], ["2", "1.100", "1.220", "1.340"])
        self.assertIn("run 3: exit 1, no result lines", t)
        self.assertIn("run 3 (exit 1), the last line on stderr: `needs root (ip netns)`", t)

    def test_map_runs_inside_one_call(self):
        self.group("map", [MAP])
        t = self.write(["map"], runs=2)
        self.assertEqual(self.row(t, "lasercam map, wall")[2:6], ["2", "201.5", "316.0", "430.5"])
        self.assertEqual(self.row(t, "ATE, first-pose frame")[5], "14.1")
        self.assertEqual(self.row(t, "poses flagged")[5], "2")
        self.assertIn("within the recording time met in 1 of 2 runs, within 2 GB in 2 of 2", t)
        self.assertIn("2 map run(s) parsed of the 2 asked for", t)

    def test_daemon(self):
        self.group("daemon", [DAEMON])
        t = self.write(["daemon"], runs=1)
        self.assertEqual(self.row(t, "full: CPU")[4], "1.340")
        self.assertEqual(self.row(t, "sick-only: of them wake-ups (voluntary)")[4], "61.2")
        self.assertEqual(self.row(t, "idle: CPU")[4], "0.021")

    def test_registration_ratio_per_run_through_summarise_runs(self):
        self.group("registration", [REGISTRATION.format(ours=48.8), REGISTRATION.format(ours=68.0)])
        t = self.write(["registration"], runs=2)
        # 676.0 / 68.0 = 9.94 and 676.0 / 48.8 = 13.85; the median of two is their mean, 11.895
        self.assertEqual(self.row(t, "synth80k_0.3m_3deg full/1t: ratio pcl_gicp / planes+icp")[2:6],
                         ["2", "9.94", "11.89", "13.85"])
        self.assertIn("summarise_runs.py", t)
        self.assertIn("| synth80k_0.3m_3deg | full/1t | pcl_gicp |", t)

    def test_block_placed_after_the_intro_and_other_groups_kept(self):
        self.group("sweeps", [SWEEPS.format(b=4.51, r=3.04)])
        self.write(["sweeps"], runs=1)
        (self.root / "work" / "sweeps" / "meta").unlink()
        self.group("map", [], not_run="bench/map/run_map_bench.sh missing")
        t = self.write(["map"], runs=1)
        self.assertLess(t.index("in two lines."), t.index(figures_table.BEGIN))
        self.assertLess(t.index(figures_table.END), t.index("## Fuzzing"))
        self.assertIn("hand-written", t)
        self.assertEqual(t.count(figures_table.BEGIN), 1)
        self.assertEqual(self.row(t, "assemble_sweep (per-beam tilt, mixed filter) / baseline")[4], "3.04")
        self.assertIn("**not run: bench/map/run_map_bench.sh missing**", t)
        self.assertIn("not run: not measured yet (`bench/figures --only demo`)", t)


if __name__ == "__main__":
    unittest.main()
