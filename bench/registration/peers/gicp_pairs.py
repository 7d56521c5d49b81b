#!/usr/bin/env python3
"""small_gicp's GICP on the pairs bench_registration gives it: the peer of its timing rows.

    gicp_pairs.py MANIFEST --threads N --repeat K [--downsampling M]
                  [--max-correspondence M] [--max-iterations I]

MANIFEST has one pair a line, `NAME SOURCE TARGET`, the two clouds as raw little-endian
float32 x y z triplets (12 bytes a point; the paths relative to the manifest's folder).
Every pair is registered K times from the identity, each run timed alone
(time.perf_counter and time.process_time around the whole preprocessing and the registration; the clouds are
already in memory as float64):

- --downsampling M > 0: small_gicp.align on the given points, which voxel-downsamples both
  at M, estimates covariances, builds the target's KdTree and aligns (the peer as used);
- --downsampling 0: the points as given (the same points the other methods get): a
  small_gicp.PointCloud each, KdTrees, covariances from 20 neighbours (small_gicp's default),
  then align with the target's tree.

Prints one line per pair on stdout:
    NAME CONVERGED ITERATIONS SOURCE_POINTS SECONDS,... CPU_SECONDS,... M00 M01 ... M33
(wall-clock and process CPU time of each run, T_target_source row-major; SOURCE_POINTS -1
when align downsampled them), after `#` lines naming the versions and the settings.
Exit 0 when every pair was run, 2 usage, 3 unreadable input.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np


class InputError(Exception):
    """The manifest or a cloud is missing or malformed (exit 3)."""


def read_xyz32(path: Path) -> np.ndarray:
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from e
    if len(raw) % 12 != 0:
        raise InputError(f"{path}: {len(raw)} bytes, not a whole number of float32 x y z triplets")
    xyz = np.frombuffer(raw, dtype="<f4").reshape(-1, 3).astype(np.float64)
    if len(xyz) < 3:
        raise InputError(f"{path}: {len(xyz)} point(s); registration needs more")
    if not np.isfinite(xyz).all():
        raise InputError(f"{path}: non-finite coordinates")
    return np.ascontiguousarray(xyz)


def read_manifest(path: Path) -> list[tuple[str, np.ndarray, np.ndarray]]:
    try:
        lines = path.read_text().splitlines()
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from e
    pairs = []
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.startswith("#"):
            continue
        words = line.split()
        if len(words) != 3:
            raise InputError(f"{path}:{n}: expected NAME SOURCE TARGET, got {len(words)} field(s)")
        name, src, tgt = words
        pairs.append((name, read_xyz32(path.parent / src), read_xyz32(path.parent / tgt)))
    if not pairs:
        raise InputError(f"{path}: no pairs")
    return pairs


def register(small_gicp, source, target, args):
    """One timed registration of source onto target: (result, seconds, source points used)."""
    t0, c0 = time.perf_counter(), time.process_time()
    if args.downsampling > 0:
        r = small_gicp.align(target, source, registration_type="GICP",
                             downsampling_resolution=args.downsampling,
                             max_correspondence_distance=args.max_correspondence,
                             num_threads=args.threads, max_iterations=args.max_iterations)
        used = -1  # downsampled inside align; not reported by it
    else:
        t = small_gicp.PointCloud(target)
        s = small_gicp.PointCloud(source)
        t_tree = small_gicp.KdTree(t, num_threads=args.threads)
        s_tree = small_gicp.KdTree(s, num_threads=args.threads)
        small_gicp.estimate_covariances(t, t_tree, num_neighbors=20, num_threads=args.threads)
        small_gicp.estimate_covariances(s, s_tree, num_neighbors=20, num_threads=args.threads)
        r = small_gicp.align(t, s, t_tree, registration_type="GICP",
                             max_correspondence_distance=args.max_correspondence,
                             num_threads=args.threads, max_iterations=args.max_iterations)
        used = len(source)
    return r, time.perf_counter() - t0, time.process_time() - c0, used


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("manifest", type=Path)
    ap.add_argument("--threads", type=int, required=True, help="small_gicp num_threads")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per pair")
    ap.add_argument("--downsampling", type=float, default=0.1,
                    help="voxel size in m for small_gicp.align; 0: use the points as given")
    ap.add_argument("--max-correspondence", type=float, default=1.0)
    ap.add_argument("--max-iterations", type=int, default=100,
                    help="small_gicp's default is 20; more lets it converge from the identity")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return 2 if e.code else 0
    if args.threads < 1 or args.repeat < 1 or args.downsampling < 0:
        print("gicp_pairs.py: --threads and --repeat must be >= 1, --downsampling >= 0",
              file=sys.stderr)
        return 2
    try:
        pairs = read_manifest(args.manifest)
    except InputError as e:
        print(f"gicp_pairs.py: {e}", file=sys.stderr)
        return 3

    import small_gicp
    try:
        from importlib.metadata import version
        v = version("small-gicp")
    except Exception:  # noqa: BLE001 - the version is only reported
        v = "?"
    print(f"# small_gicp {v}, numpy {np.__version__}, threads {args.threads}, repeat {args.repeat}, "
          f"downsampling {args.downsampling:g}, max correspondence {args.max_correspondence:g}, "
          f"max iterations {args.max_iterations}")
    for name, source, target in pairs:
        secs, cpus = [], []
        for _ in range(args.repeat):
            r, s, c, used = register(small_gicp, source, target, args)
            secs.append(s)
            cpus.append(c)
        T = np.asarray(r.T_target_source)
        print(name, int(bool(r.converged)), int(r.iterations), used,
              ",".join(f"{s:.6f}" for s in secs), ",".join(f"{c:.6f}" for c in cpus), " ".join(f"{x:.12g}" for x in T.reshape(-1)),
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
