#!/usr/bin/env python3
"""Registration peers on lasercam's own sweeps: KISS-ICP and small_gicp's GICP.

Reads the per-sweep clouds that `lasercam sweeps LOG --out DIR --frame base` writes
(DIR/sweep_NNNN.pcd and DIR/sweeps.json), registers every sweep onto the one before it with
each peer, in two modes (from the identity, and from the previous step: constant velocity),
chains the steps into a trajectory, and scores every trajectory against the simulator's
truth (poses.tum) by time: ATE after expressing both trajectories relative to their first
pose, ATE after the best rigid alignment (Umeyama, no scale), the worst consecutive-pair
error and the time per pair. Trajectories given with --ours are scored the same way.

    peers.py SWEEPS_DIR TRUTH_POSES_TUM --json OUT.json [--ours LABEL=TUM[:PAIRS_JSONL]]...

Writes OUT.json and prints a Markdown table on stdout. Exit 0 when every run was scored,
1 when a trajectory could not be matched to the truth, 2 usage, 3 unreadable input.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

THREADS = 2  # what lasercam's registration uses on this machine (all cores)


class InputError(Exception):
    """An input file is missing or malformed (exit 3)."""


# ----------------------------------------------------------------------------------------
# Files

_PCD_TYPES = {
    ("F", 4): "<f4", ("F", 8): "<f8",
    ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4", ("U", 8): "<u8",
    ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4", ("I", 8): "<i8",
}


def read_pcd(path: Path) -> dict[str, np.ndarray]:
    """Every field of a PCD file (DATA binary or ascii) as arrays, one row per point."""
    raw = path.read_bytes()
    header: dict[str, list[str]] = {}
    pos = 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0:
            raise InputError(f"{path}: no DATA line (not a PCD file, or its header is cut short)")
        line = raw[pos:end].decode("ascii", "replace").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *words = line.split()
        header[key.upper()] = words
        if key.upper() == "DATA":
            break
    names = header.get("FIELDS") or header.get("COLUMNS")
    if not names:
        raise InputError(f"{path}: no FIELDS line")
    sizes = [int(s) for s in header.get("SIZE", [])]
    types = header.get("TYPE", [])
    counts = [int(c) for c in header.get("COUNT", ["1"] * len(names))]
    if not (len(sizes) == len(types) == len(counts) == len(names)):
        raise InputError(f"{path}: FIELDS, SIZE, TYPE and COUNT differ in length")
    width = int(header.get("WIDTH", ["-1"])[0])
    height = int(header.get("HEIGHT", ["1"])[0])
    points = int(header.get("POINTS", [str(width * height)])[0])
    if width < 0 or points != width * height:
        raise InputError(f"{path}: POINTS {points} is not WIDTH x HEIGHT")
    dtype_fields = []
    for name, size, typ, count in zip(names, sizes, types, counts):
        if (typ, size) not in _PCD_TYPES:
            raise InputError(f"{path}: field {name}: TYPE {typ} SIZE {size} not supported")
        # PCL pads with fields named "_"; keep them apart so that the names stay unique.
        dtype_fields.append((f"_{len(dtype_fields)}" if name == "_" else name,
                             _PCD_TYPES[(typ, size)], (count,) if count > 1 else ()))
    dtype = np.dtype(dtype_fields)
    mode = header["DATA"][0] if header["DATA"] else ""
    if mode == "binary":
        need = points * dtype.itemsize
        if len(raw) - pos < need:
            raise InputError(f"{path}: data cut short: {len(raw) - pos} bytes of {need}")
        rec = np.frombuffer(raw, dtype=dtype, count=points, offset=pos)
    elif mode == "ascii":
        table = np.loadtxt(raw[pos:].decode("ascii").splitlines(), ndmin=2)
        if table.shape[0] != points:
            raise InputError(f"{path}: {table.shape[0]} rows of {points}")
        rec = np.zeros(points, dtype=dtype)
        col = 0
        for name, _, _, count in zip(names, sizes, types, counts):
            rec[name] = table[:, col] if count == 1 else table[:, col:col + count]
            col += count
    else:
        raise InputError(f"{path}: DATA {mode!r} not supported (binary and ascii are)")
    return {n: np.asarray(rec[n]) for n in dtype.names}


def read_cloud_xyz(path: Path) -> np.ndarray:
    """x y z of a PCD file as float64 (N, 3), points with a non-finite coordinate left out."""
    fields = read_pcd(path)
    for axis in ("x", "y", "z"):
        if axis not in fields:
            raise InputError(f"{path}: no field {axis!r}")
    xyz = np.column_stack([fields["x"], fields["y"], fields["z"]]).astype(np.float64)
    return np.ascontiguousarray(xyz[np.isfinite(xyz).all(axis=1)])


@dataclass
class Sweep:
    index: int  # position in sweeps.json
    sweep_id: int
    t: float  # start, seconds (the daemon's clock, as truth/poses.tum and trajectory.tum)
    xyz: np.ndarray


def read_sweeps(folder: Path) -> list[Sweep]:
    summary = folder / "sweeps.json"
    try:
        doc = json.loads(summary.read_text())
    except OSError as e:
        raise InputError(f"{summary}: cannot read: {e.strerror}") from e
    except json.JSONDecodeError as e:
        raise InputError(f"{summary}: not JSON: {e}") from e
    out = []
    for i, s in enumerate(doc.get("sweeps", [])):
        if "file" not in s or "start_utime" not in s:
            raise InputError(f"{summary}: sweep {i} has no 'file' or 'start_utime'")
        path = folder / s["file"]
        if path.suffix != ".pcd":
            raise InputError(f"{path}: peers.py reads PCD sweeps (lasercam sweeps --format pcd)")
        out.append(Sweep(i, int(s.get("id", i)), s["start_utime"] * 1e-6, read_cloud_xyz(path)))
    if len(out) < 2:
        raise InputError(f"{summary}: {len(out)} sweep(s); registration needs at least 2")
    return out


def quat_to_matrix(qx: float, qy: float, qz: float, qw: float) -> np.ndarray:
    n = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    x, y, z, w = qx / n, qy / n, qz / n, qw / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(r: np.ndarray) -> tuple[float, float, float, float]:
    """(qx, qy, qz, qw) of a rotation matrix, qw >= 0."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4)
    else:
        i = int(np.argmax([r[0, 0], r[1, 1], r[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 1e-300))
        v = [0.0, 0.0, 0.0]
        v[i] = s / 4
        v[j] = (r[j, i] + r[i, j]) / s
        v[k] = (r[k, i] + r[i, k]) / s
        q = (v[0], v[1], v[2], (r[k, j] - r[j, k]) / s)
    if q[3] < 0:
        q = tuple(-c for c in q)
    return q


def read_tum(path: Path) -> list[tuple[float, np.ndarray]]:
    poses = []
    try:
        text = path.read_text()
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from e
    for n, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        v = line.split()
        if len(v) != 8:
            raise InputError(f"{path}:{n}: expected 8 numbers (t tx ty tz qx qy qz qw), got {len(v)}")
        try:
            t, tx, ty, tz, qx, qy, qz, qw = (float(x) for x in v)
        except ValueError as e:
            raise InputError(f"{path}:{n}: {e}") from e
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(qx, qy, qz, qw)
        T[:3, 3] = (tx, ty, tz)
        poses.append((t, T))
    if not poses:
        raise InputError(f"{path}: no poses")
    return poses


def write_tum(path: Path, traj: list[tuple[float, np.ndarray]]) -> None:
    with path.open("w") as f:
        for t, T in traj:
            q = matrix_to_quat(T[:3, :3])
            f.write(f"{t:.6f} {T[0, 3]:.6f} {T[1, 3]:.6f} {T[2, 3]:.6f} "
                    f"{q[0]:.9f} {q[1]:.9f} {q[2]:.9f} {q[3]:.9f}\n")


# ----------------------------------------------------------------------------------------
# Metrics

def rotation_angle_deg(r: np.ndarray) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0))))


def rigid_alignment(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R, t minimising sum |dst_i - (R src_i + t)|^2 (Umeyama 1991 without scale)."""
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    cov = (dst - mu_d).T @ (src - mu_s) / len(src)
    u, _, vt = np.linalg.svd(cov)
    fix = np.diag([1.0, 1.0, 1.0 if np.linalg.det(u) * np.linalg.det(vt) > 0 else -1.0])
    r = u @ fix @ vt
    return r, mu_d - r @ mu_s


def match_by_time(est, truth, tol_s):
    """(t, estimated pose, true pose) for the poses whose times agree within tol_s."""
    t_truth = np.array([t for t, _ in truth])
    matched, worst_dt = [], 0.0
    for t, T in est:
        i = int(np.argmin(np.abs(t_truth - t)))
        dt = float(abs(t_truth[i] - t))
        if dt <= tol_s:
            matched.append((t, T, truth[i][1]))
            worst_dt = max(worst_dt, dt)
    return matched, worst_dt


def score(est, truth, tol_s):
    """ATE (both trajectories relative to their first matched pose; and after the best rigid
    alignment), end-point error, and the error of every consecutive step."""
    matched, worst_dt = match_by_time(est, truth, tol_s)
    res = {"poses": len(est), "matched": len(matched), "max_time_offset_s": worst_dt}
    if len(matched) < 2:
        res["error"] = (f"{len(est)} pose(s), {len(matched)} within {tol_s} s of a true pose: "
                        "nothing to score")
        return res
    e0inv = np.linalg.inv(matched[0][1])
    g0inv = np.linalg.inv(matched[0][2])
    pe = np.array([(e0inv @ E)[:3, 3] for _, E, _ in matched])
    pg = np.array([(g0inv @ G)[:3, 3] for _, _, G in matched])
    d = np.linalg.norm(pe - pg, axis=1)
    r, t = rigid_alignment(pe, pg)
    da = np.linalg.norm(pe @ r.T + t - pg, axis=1)
    pairs = []
    for k in range(1, len(matched)):
        de = np.linalg.inv(matched[k - 1][1]) @ matched[k][1]
        dg = np.linalg.inv(matched[k - 1][2]) @ matched[k][2]
        err = np.linalg.inv(dg) @ de
        pairs.append({
            "t": matched[k][0],
            "true_step_m": float(np.linalg.norm(dg[:3, 3])),
            "true_step_deg": rotation_angle_deg(dg[:3, :3]),
            "error_m": float(np.linalg.norm(err[:3, 3])),
            "error_deg": rotation_angle_deg(err[:3, :3]),
        })
    em = np.array([p["error_m"] for p in pairs])
    ed = np.array([p["error_deg"] for p in pairs])
    res.update({
        "ate_rmse_m": float(np.sqrt(np.mean(d ** 2))),
        "ate_max_m": float(d.max()),
        "ate_aligned_rmse_m": float(np.sqrt(np.mean(da ** 2))),
        "end_error_m": float(d[-1]),
        "pair_rms_m": float(np.sqrt(np.mean(em ** 2))),
        "pair_rms_deg": float(np.sqrt(np.mean(ed ** 2))),
        "worst_pair_m": float(em.max()),
        "worst_pair_deg": float(ed.max()),
        "worst_pair_index": int(np.argmax(em)) + 1,
        "pairs_over_10cm_or_1deg": int(np.sum((em > 0.10) | (ed > 1.0))),
        "pairs": pairs,
    })
    return res


# ----------------------------------------------------------------------------------------
# Peers

@dataclass
class KissParams:
    voxel_size: float  # KISS-ICP's mapping.voxel_size: the map keeps points 0.5 voxel apart
    max_range: float   # and the source is thinned to 1.5 voxel, as KissICP.voxelize does
    max_points_per_voxel: int = 20  # the rest are KISS-ICP's defaults
    max_num_iterations: int = 500
    convergence_criterion: float = 1e-4
    initial_threshold: float = 2.0
    min_motion_th: float = 0.1


def _kiss_threshold(p: KissParams):
    from kiss_icp.config import KISSConfig
    from kiss_icp.threshold import AdaptiveThreshold
    cfg = KISSConfig()
    cfg.data.max_range = p.max_range
    cfg.data.deskew = False
    cfg.mapping.voxel_size = p.voxel_size
    cfg.adaptive_threshold.initial_threshold = p.initial_threshold
    cfg.adaptive_threshold.min_motion_th = p.min_motion_th
    return AdaptiveThreshold(cfg)


class KissPair:
    """KISS-ICP's own pieces, one sweep as one scan, pair by pair: the previous sweep alone
    in a VoxelHashMap (thinned to 0.5 voxel, as KissICP.voxelize thins a frame for the map),
    this sweep thinned to 0.5 then 1.5 voxel (KissICP.voxelize), then
    Registration.align_points_to_map with KISS-ICP's adaptive threshold (3 sigma gate, sigma
    kernel), the threshold updated with each step's deviation from its initial guess as
    KissICP.register_frame updates it."""

    def __init__(self, p: KissParams):
        from kiss_icp.registration import Registration
        self.p = p
        self.threshold = _kiss_threshold(p)
        self.registration = Registration(p.max_num_iterations, p.convergence_criterion, THREADS)

    def __call__(self, target: np.ndarray, source: np.ndarray, init: np.ndarray):
        from kiss_icp.mapping import VoxelHashMap
        from kiss_icp.voxelization import voxel_down_sample
        p = self.p
        target_map = VoxelHashMap(p.voxel_size, p.max_range, p.max_points_per_voxel)
        target_map.update(voxel_down_sample(target, 0.5 * p.voxel_size), np.eye(4))
        src = voxel_down_sample(voxel_down_sample(source, 0.5 * p.voxel_size), 1.5 * p.voxel_size)
        sigma = self.threshold.get_threshold()
        T = np.asarray(self.registration.align_points_to_map(
            points=src, voxel_map=target_map, initial_guess=init,
            max_correspondance_distance=3.0 * sigma, kernel=sigma))
        self.threshold.update_model_deviation(np.linalg.inv(init) @ T)
        return T, {"sigma_m": float(sigma), "source_points": int(len(src))}


def run_kiss_local_map(sweeps: list[Sweep], p: KissParams, use_prior: bool):
    """KISS-ICP's odometry as KissICP.register_frame runs it, one sweep as one scan: each
    sweep registered onto the local map of the sweeps before it (one VoxelHashMap; points
    beyond max_range of the current pose dropped), from last_pose @ last_delta (constant
    velocity) or, with no prior, from last_pose. Deskew off: sweeps are assembled already."""
    from kiss_icp.mapping import VoxelHashMap
    from kiss_icp.registration import Registration
    from kiss_icp.voxelization import voxel_down_sample
    threshold = _kiss_threshold(p)
    registration = Registration(p.max_num_iterations, p.convergence_criterion, THREADS)
    local_map = VoxelHashMap(p.voxel_size, p.max_range, p.max_points_per_voxel)
    local_map.update(voxel_down_sample(sweeps[0].xyz, 0.5 * p.voxel_size), np.eye(4))
    poses, seconds, info = [np.eye(4)], [], []
    last_delta = np.eye(4)
    for k in range(1, len(sweeps)):
        t0 = time.perf_counter()
        frame = voxel_down_sample(sweeps[k].xyz, 0.5 * p.voxel_size)
        src = voxel_down_sample(frame, 1.5 * p.voxel_size)
        sigma = threshold.get_threshold()
        guess = poses[-1] @ last_delta if use_prior else poses[-1].copy()
        T = np.asarray(registration.align_points_to_map(
            points=src, voxel_map=local_map, initial_guess=guess,
            max_correspondance_distance=3.0 * sigma, kernel=sigma))
        threshold.update_model_deviation(np.linalg.inv(guess) @ T)
        local_map.update(frame, T)
        seconds.append(time.perf_counter() - t0)
        last_delta = np.linalg.inv(poses[-1]) @ T
        poses.append(T)
        info.append({"sigma_m": float(sigma), "source_points": int(len(src))})
    return poses, seconds, info


@dataclass
class GicpParams:
    downsampling_resolution: float = 0.1  # as PCL's GICP in bench_registration; our source voxel
    max_correspondence_distance: float = 1.0  # as PCL's GICP in bench_registration
    max_iterations: int = 100  # small_gicp's default is 20; more lets it converge from far


class GicpPair:
    """small_gicp.align (GICP): downsampling, covariances and the KdTree inside the call."""

    def __init__(self, p: GicpParams):
        self.p = p

    def __call__(self, target: np.ndarray, source: np.ndarray, init: np.ndarray):
        import small_gicp
        r = small_gicp.align(
            target, source, init_T_target_source=init, registration_type="GICP",
            downsampling_resolution=self.p.downsampling_resolution,
            max_correspondence_distance=self.p.max_correspondence_distance,
            num_threads=THREADS, max_iterations=self.p.max_iterations)
        return np.asarray(r.T_target_source), {
            "converged": bool(r.converged), "iterations": int(r.iterations),
            "inliers": int(r.num_inliers)}


def run_sequence(sweeps: list[Sweep], make_pair, use_prior: bool):
    """T_first_k for every sweep, each registered onto the one before it, from the identity
    or from the previous step (constant velocity)."""
    pair = make_pair()
    poses = [np.eye(4)]
    step = np.eye(4)
    seconds, info = [], []
    for k in range(1, len(sweeps)):
        init = step.copy() if use_prior else np.eye(4)
        t0 = time.perf_counter()
        T, extra = pair(sweeps[k - 1].xyz, sweeps[k].xyz, init)
        seconds.append(time.perf_counter() - t0)
        if not np.all(np.isfinite(T)):
            extra["non_finite"] = True
            T = np.eye(4)
        info.append(extra)
        step = T
        poses.append(poses[-1] @ T)
    return poses, seconds, info


# ----------------------------------------------------------------------------------------
# Output

def fmt_cm(v):
    return "n/a" if v is None else f"{100 * v:.1f}"


def markdown_table(rows) -> str:
    out = ["| method | mode | pairs | ATE cm | ATE aligned cm | ATE max cm | end cm "
           "| worst pair cm | worst pair deg | pairs > 10 cm or 1 deg | ms per pair |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        s = r["score"]
        if "error" in s:
            out.append(f"| {r['method']} | {r['mode']} | - | {s['error']} | | | | | | | |")
            continue
        ms = r.get("ms_per_pair_median")
        out.append(
            f"| {r['method']} | {r['mode']} | {s['matched'] - 1} | {fmt_cm(s['ate_rmse_m'])} "
            f"| {fmt_cm(s['ate_aligned_rmse_m'])} | {fmt_cm(s['ate_max_m'])} | {fmt_cm(s['end_error_m'])} "
            f"| {fmt_cm(s['worst_pair_m'])} | {s['worst_pair_deg']:.2f} | {s['pairs_over_10cm_or_1deg']} "
            f"| {'n/a' if ms is None else f'{ms:.0f}'} |")
    return "\n".join(out)


def our_pair_seconds(pairs_jsonl: Path):
    """seconds_planes + seconds_icp of the consecutive edges (source = target + 1) in lasercam
    map's pairs.jsonl: the registration of a pair as lasercam times it itself."""
    secs = []
    for line in pairs_jsonl.read_text().splitlines():
        if not line.strip():
            continue
        e = json.loads(line)
        src, tgt = e.get("source_sweep"), e.get("target_sweep")
        r = e.get("result", {})
        if src is None or tgt is None or src != tgt + 1 or "seconds_planes" not in r:
            continue  # window edges and loop closures are not consecutive pairs
        secs.append(float(r["seconds_planes"]) + float(r.get("seconds_icp", 0.0)))
    return secs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweeps", type=Path, help="folder of lasercam sweeps --frame base (sweeps.json, sweep_NNNN.pcd)")
    ap.add_argument("truth", type=Path, help="the simulator's truth poses.tum")
    ap.add_argument("--json", type=Path, required=True, help="results file to write")
    ap.add_argument("--ours", action="append", default=[], metavar="LABEL=TUM[:PAIRS_JSONL]",
                    help="a lasercam trajectory to score the same way (and its pairs.jsonl for times)")
    ap.add_argument("--ours-seconds", action="append", default=[], metavar="LABEL=SECONDS",
                    help="wall time of the command that made LABEL (kept in the JSON)")
    ap.add_argument("--tum-dir", type=Path, help="also write each peer trajectory here as TUM")
    ap.add_argument("--time-tolerance", type=float, default=0.5,
                    help="seconds, matching poses to the truth (sweeps are 2.5 s or more apart; "
                         "a sweep's start in sweeps.json can differ from the truth's by 0.1 s)")
    ap.add_argument("--kiss-voxel", default="1.0,0.5,0.25",
                    help="KISS-ICP voxel_size(s), comma-separated, one set of rows each (1.0 is "
                         "KISS-ICP's default config)")
    ap.add_argument("--gicp-downsampling", default="0.1,0.25",
                    help="small_gicp downsampling_resolution(s), comma-separated (0.1 as PCL's "
                         "GICP in bench_registration, 0.25 small_gicp's default)")
    ap.add_argument("--gicp-max-correspondence", type=float, default=GicpParams.max_correspondence_distance)
    ap.add_argument("--gicp-max-iterations", type=int, default=GicpParams.max_iterations)
    ap.add_argument("--methods", default="kiss_icp_map,kiss_icp_pair,small_gicp",
                    help="which peers, comma-separated")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return 2 if e.code else 0

    try:
        sweeps = read_sweeps(args.sweeps)
        truth = read_tum(args.truth)
        ours = []
        for spec in args.ours:
            label, _, rest = spec.partition("=")
            tum, _, pairs = rest.partition(":")
            if not label or not tum:
                print(f"peers.py: --ours {spec!r}: expected LABEL=TUM[:PAIRS_JSONL]", file=sys.stderr)
                return 2
            ours.append((label, read_tum(Path(tum)), Path(pairs) if pairs else None))
    except InputError as e:
        print(f"peers.py: {e}", file=sys.stderr)
        return 3
    wall = {}
    for spec in args.ours_seconds:
        label, _, v = spec.partition("=")
        wall[label] = float(v)

    import kiss_icp
    import small_gicp

    max_range = float(max(np.linalg.norm(s.xyz, axis=1).max() for s in sweeps))
    kiss_max_range = float(math.ceil(max_range))  # the map drops points beyond it: keep every one
    try:
        voxels = [float(v) for v in args.kiss_voxel.split(",") if v.strip()]
        downs = [float(v) for v in args.gicp_downsampling.split(",") if v.strip()]
    except ValueError:
        print("peers.py: --kiss-voxel and --gicp-downsampling take numbers, comma-separated", file=sys.stderr)
        return 2
    kps = [KissParams(voxel_size=v, max_range=kiss_max_range) for v in voxels]
    gps = [GicpParams(d, args.gicp_max_correspondence, args.gicp_max_iterations) for d in downs]
    # name -> (label, runner(sweeps, use_prior) -> (poses, seconds, info))
    runners = {}
    for kp in kps:
        v = f"{kp.voxel_size:g}"
        runners[f"kiss_icp_map@{v}"] = (
            f"KISS-ICP local map, voxel {v} m",
            lambda sw, prior, kp=kp: run_kiss_local_map(sw, kp, prior))
    for kp in kps:
        v = f"{kp.voxel_size:g}"
        runners[f"kiss_icp_pair@{v}"] = (
            f"KISS-ICP pairwise, voxel {v} m",
            lambda sw, prior, kp=kp: run_sequence(sw, lambda: KissPair(kp), prior))
    for gp in gps:
        d = f"{gp.downsampling_resolution:g}"
        runners[f"small_gicp@{d}"] = (
            f"small_gicp GICP, downsampling {d} m",
            lambda sw, prior, gp=gp: run_sequence(sw, lambda: GicpPair(gp), prior))
    wanted = [m.strip() for m in args.methods.split(",") if m.strip()]
    chosen = []
    for m in wanted:
        hit = [name for name in runners if name == m or name.split("@")[0] == m]
        if not hit:
            print(f"peers.py: --methods: unknown {m!r} (kiss_icp_map, kiss_icp_pair, small_gicp)",
                  file=sys.stderr)
            return 2
        chosen += [h for h in hit if h not in chosen]

    rows = []
    for label, traj, pairs in ours:
        row = {"method": label, "mode": "as shipped", "score": score(traj, truth, args.time_tolerance)}
        if pairs is not None and pairs.exists():
            secs = our_pair_seconds(pairs)
            if secs:
                row["ms_per_pair_median"] = 1000 * float(np.median(secs))
                row["ms_per_pair_source"] = f"{pairs.name}: seconds_planes + seconds_icp of consecutive edges"
        if label in wall and len(traj) > 1:
            row["command_seconds"] = wall[label]
            row["command_ms_per_pair"] = 1000 * wall[label] / (len(traj) - 1)
        rows.append(row)

    for m in chosen:
        label, runner = runners[m]
        for use_prior in (False, True):
            mode = "previous step" if use_prior else "no prior"
            poses, secs, info = runner(sweeps, use_prior)
            traj = [(s.t, T) for s, T in zip(sweeps, poses)]
            row = {"method": label, "key": m, "mode": mode,
                   "score": score(traj, truth, args.time_tolerance),
                   "ms_per_pair_median": 1000 * float(np.median(secs)),
                   "ms_per_pair_mean": 1000 * float(np.mean(secs)),
                   "seconds": secs, "info": info}
            if m.startswith("small_gicp"):
                row["not_converged"] = sum(1 for i in info if not i["converged"])
            rows.append(row)
            if args.tum_dir:
                args.tum_dir.mkdir(parents=True, exist_ok=True)
                name = m.replace("@", "_") + ("_prior" if use_prior else "_identity")
                write_tum(args.tum_dir / f"{name}.tum", traj)
            print(f"peers.py: {label} ({mode}): median {row['ms_per_pair_median']:.0f} ms per pair",
                  file=sys.stderr)

    doc = {
        "date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        "machine": {"cpus": os.cpu_count(), "load_average": os.getloadavg(),
                    "platform": platform.platform(), "python": platform.python_version()},
        "versions": {"kiss_icp": getattr(kiss_icp, "__version__", "?"),
                     "small_gicp": _version("small_gicp", small_gicp), "numpy": np.__version__},
        "threads": THREADS,
        "sweeps_dir": str(args.sweeps), "truth": str(args.truth),
        "sweeps": len(sweeps), "points": int(sum(len(s.xyz) for s in sweeps)),
        "max_range_m": max_range,
        "kiss_icp": [vars(kp) for kp in kps], "small_gicp": [vars(gp) for gp in gps],
        "time_tolerance_s": args.time_tolerance,
        "rows": rows,
    }
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(doc, indent=1))
    print(markdown_table(rows))
    return 0 if all("error" not in r["score"] for r in rows) else 1


def _version(dist: str, module) -> str:
    try:
        from importlib.metadata import version
        return version(dist.replace("_", "-"))
    except Exception:  # noqa: BLE001 - a version is only reported
        return getattr(module, "__version__", "?")


if __name__ == "__main__":
    sys.exit(main())
