#!/usr/bin/env python3
"""One Markdown table from several runs of bench_registration (its stdout, one file a run).

    python3 bench/registration/summarise_runs.py RUN1.txt RUN2.txt RUN3.txt [--methods a,b]

For every pair, block and method: the runs' median times as min / median / max across the
runs, the median CPU time, and the error of the last run (every run gives the same
transform to the printed digits unless the method is non-deterministic), then the ratio of
the medians to planes+icp's in the same block. Standard library only.
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path


def read_rows(path: Path) -> dict:
    rows = {}
    for line in path.read_text().splitlines():
        w = line.split()
        # pair block method points ms_min ms_med ms_max cpu_ms err_m err_deg overlap rmse_m
        if len(w) < 12 or "/" not in w[1] or not w[1].split("/")[1].endswith("t"):
            continue
        try:
            nums = [float(x) for x in w[3:12]]
        except ValueError:
            continue
        rows[(w[0], w[1], w[2])] = {"points": int(nums[0]), "ms_med": nums[2], "cpu_ms": nums[4],
                                    "err_m": nums[5], "err_deg": nums[6], "overlap": nums[7],
                                    "converged": "not converged" not in line}
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--methods", default="planes+icp,icp,small_gicp,pcl_gicp,pcl_icp")
    args = ap.parse_args(argv)
    runs = []
    for p in args.runs:
        try:
            runs.append(read_rows(p))
        except OSError as e:
            print(f"summarise_runs.py: {p}: {e.strerror}", file=sys.stderr)
            return 3
        if not runs[-1]:
            print(f"summarise_runs.py: {p}: no result rows (not bench_registration output?)",
                  file=sys.stderr)
            return 3
    methods = [m for m in args.methods.split(",") if m]
    keys = []
    for r in runs:
        for k in r:
            if k not in keys:
                keys.append(k)
    print(f"{len(runs)} run(s). ms: the runs' medians, min / median / max across the runs; "
          "cpu: median of the runs' CPU medians; ratio: median / planes+icp's median, same block.\n")
    print("| pair | block | method | points | ms min / med / max | cpu ms | error cm / deg (or overlap) | ratio |")
    print("| --- | --- | --- | ---: | ---: | ---: | --- | ---: |")
    for pair, block, method in keys:
        if method not in methods:
            continue
        got = [r[(pair, block, method)] for r in runs if (pair, block, method) in r]
        ms = [g["ms_med"] for g in got]
        ref = [r[(pair, block, "planes+icp")]["ms_med"] for r in runs if (pair, block, "planes+icp") in r]
        last = got[-1]
        err = (f"{100 * last['err_m']:.2f} / {last['err_deg']:.3f}" if last["err_m"] >= 0
               else f"overlap {last['overlap']:.3f}")
        if not last["converged"]:
            err += " (not converged)"
        ratio = f"{statistics.median(ms) / statistics.median(ref):.2f}x" if ref else "n/a"
        print(f"| {pair} | {block} | {method} | {last['points']} | {min(ms):.1f} / "
              f"{statistics.median(ms):.1f} / {max(ms):.1f} | "
              f"{statistics.median(g['cpu_ms'] for g in got):.1f} | {err} | {ratio} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
