"""LAS against an independent reader and writer (laspy), on the real chain's log.

1. `lasercam sweeps LOG --format las` and `--format pcd` (and `colorize` both ways, for the
   colours): laspy reads every LAS file and each point is checked against the PCD of the
   same cloud, read here by a parser of our own: coordinates within 0.5 mm, intensity =
   round(256 x ours), RGB = 257 x ours (0 where uncoloured), GPS time = the point's time,
   weight / row / col extra bytes, point source ID = capture, and the header (1.4, format 7,
   scale 0.001, offset floor(min), legacy count 0, the WKT bit).
2. laspy writes clouds (LAS 1.4 format 7 and LAS 1.2 formats 3 and 1, other scales and
   offsets, extra bytes laspy describes itself) that `lasercam fuse` and `lasercam register`
   read; their results are checked against the same commands on our PCDs.

Run by run_las_laspy.sh with the project venv's Python (laspy pinned in
bench/registration/peers/requirements.txt).
"""

import argparse
import json
import math
import pathlib
import struct
import subprocess
import sys

import laspy
import numpy as np

FAILURES = []


def check(ok, what):
    if not ok:
        FAILURES.append(what)
        print("FAIL:", what, flush=True)
    return ok


def run(tool, *args, codes=(0,)):
    cmd = [tool, *map(str, args)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in codes:
        sys.exit(f"FAILED: {' '.join(cmd)} exited {p.returncode}:\n{p.stdout}\n{p.stderr}")
    return p


PCD_TYPES = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4",
             ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4"}


def read_pcd(path):
    """Our PCD writer's output (DATA binary) as a numpy structured array."""
    data = pathlib.Path(path).read_bytes()
    pos, header = 0, {}
    while True:
        end = data.index(b"\n", pos)
        line = data[pos:end].decode()
        pos = end + 1
        if line.startswith("#"):
            continue
        key, *values = line.split()
        header[key] = values
        if key == "DATA":
            break
    if header["DATA"] != ["binary"]:
        sys.exit(f"FAILED: {path}: expected a binary PCD, got DATA {header['DATA']}")
    dtype = np.dtype([(name, PCD_TYPES[(t, int(s))])
                      for name, s, t in zip(header["FIELDS"], header["SIZE"], header["TYPE"])])
    n = int(header["POINTS"][0])
    return np.frombuffer(data, dtype=dtype, count=n, offset=pos)


def unpack_rgb(pcd):
    packed = pcd["rgb"].view("<u4")
    return (packed >> 16) & 0xFF, (packed >> 8) & 0xFF, packed & 0xFF


def compare_las_with_pcd(las_path, pcd_path, coloured):
    """One cloud: laspy's view of our LAS against our PCD of the same cloud."""
    name = pathlib.Path(las_path).name
    pcd = read_pcd(pcd_path)
    las = laspy.read(las_path)
    raw = pathlib.Path(las_path).read_bytes()
    h = las.header
    n = len(pcd)
    check(str(h.version) == "1.4", f"{name}: version {h.version}, expected 1.4")
    check(h.point_format.id == 7, f"{name}: point format {h.point_format.id}, expected 7")
    check(h.point_count == n, f"{name}: {h.point_count} points, the PCD has {n}")
    check(struct.unpack_from("<I", raw, 107)[0] == 0, f"{name}: legacy point count is not 0")
    check(struct.unpack_from("<H", raw, 6)[0] & 0x10, f"{name}: global encoding lacks the WKT bit")
    check(np.all(h.scales == 0.001), f"{name}: scales {h.scales}, expected 0.001")
    xyz = np.stack([pcd["x"], pcd["y"], pcd["z"]], axis=1).astype(np.float64)
    check(np.array_equal(h.offsets, np.floor(xyz.min(axis=0))),
          f"{name}: offsets {h.offsets}, expected floor(min) {np.floor(xyz.min(axis=0))}")
    got = np.stack([np.asarray(las.x), np.asarray(las.y), np.asarray(las.z)], axis=1)
    err = np.abs(got - xyz)
    check(err.max() <= 0.0005 + 1e-6, f"{name}: coordinates differ by up to {err.max() * 1e3:.4f} mm")
    check(err.max() > 0.0, f"{name}: coordinates equal to the float's: not quantised?")
    want_int = np.clip(np.round(256.0 * pcd["intensity"].astype(np.float64)), 0, 65535)
    check(np.array_equal(np.asarray(las.intensity), want_int.astype(np.uint16)),
          f"{name}: intensity is not round(256 x the PCD's)")
    check(np.array_equal(np.asarray(las.gps_time), pcd["time"]), f"{name}: GPS time is not the point's time")
    check(np.array_equal(np.asarray(las["row"]), pcd["row"]) and np.array_equal(np.asarray(las["col"]), pcd["col"]),
          f"{name}: row/col extra bytes differ from the PCD's")
    if coloured:
        r, g, b = unpack_rgb(pcd)
        has = pcd["weight"] >= 0
        for got_c, want_c, c in ((las.red, r, "red"), (las.green, g, "green"), (las.blue, b, "blue")):
            want16 = np.where(has, want_c.astype(np.uint32) * 257, 0)
            check(np.array_equal(np.asarray(got_c), want16), f"{name}: {c} is not 257 x the PCD's (0 uncoloured)")
        check(np.array_equal(np.asarray(las["weight"]), pcd["weight"]), f"{name}: weight extra bytes differ")
        check(np.array_equal(np.asarray(las.point_source_id), pcd["capture"]),
              f"{name}: point source ID is not the capture")
        check(has.any() and (~has).any(), f"{name}: expected both coloured and uncoloured points")
    else:
        check("weight" not in las.point_format.extra_dimension_names, f"{name}: weight written for an uncoloured cloud")
    return n


def write_laspy(path, pcd, version, point_format, scales, offsets):
    """A cloud as another tool writes it: laspy, its own extra bytes descriptors."""
    header = laspy.LasHeader(point_format=point_format, version=version)
    header.scales = np.array(scales)
    header.offsets = np.array(offsets)
    extras = [laspy.ExtraBytesParams(name="row", type=np.uint16),
              laspy.ExtraBytesParams(name="col", type=np.uint16)]
    if "weight" in pcd.dtype.names:
        extras.append(laspy.ExtraBytesParams(name="weight", type=np.float32))
    header.add_extra_dims(extras)
    las = laspy.LasData(header)
    las.x, las.y, las.z = (pcd[a].astype(np.float64) for a in "xyz")
    las.intensity = np.round(256.0 * pcd["intensity"]).astype(np.uint16)
    if "gps_time" in las.point_format.dimension_names:
        las.gps_time = pcd["time"]
    if "red" in las.point_format.dimension_names and "rgb" in pcd.dtype.names:
        r, g, b = unpack_rgb(pcd)
        las.red, las.green, las.blue = (c.astype(np.uint16) * 257 for c in (r, g, b))
    las["row"], las["col"] = pcd["row"], pcd["col"]
    if "weight" in pcd.dtype.names:
        las["weight"] = pcd["weight"]
    las.write(str(path))


def read_tum(path):
    poses = {}
    for line in pathlib.Path(path).read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            v = [float(x) for x in line.split()]
            poses[int(round(v[0]))] = np.array(v[1:8])
    return poses


def quat_angle_deg(q1, q2):
    d = abs(float(np.dot(q1 / np.linalg.norm(q1), q2 / np.linalg.norm(q2))))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--calib", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    tool = a.tool

    # 1. Our LAS read by laspy, against our PCD of the same cloud.
    for fmt in ("pcd", "las"):
        # Exit 4: the real log has a sweep without scans; the others are written.
        run(tool, "sweeps", a.log, "--out", out / f"sweeps_{fmt}", "--format", fmt, "--no-images", "--quiet",
            codes=(0, 4))
        run(tool, "colorize", a.log, "--calib", a.calib, "--out", out / f"colour_{fmt}", "--format", fmt,
            "--quiet", codes=(0, 4))
    sweeps = json.loads((out / "sweeps_las" / "sweeps.json").read_text())["sweeps"]
    check(all(s["file"].endswith(".las") for s in sweeps), "sweeps.json names files other than .las")
    points = 0
    for s in sweeps:
        stem = s["file"][:-4]
        points += compare_las_with_pcd(out / "sweeps_las" / s["file"], out / "sweeps_pcd" / f"{stem}.pcd", False)
    coloured = sorted((out / "colour_las").glob("sweep_*.las"))
    check(len(coloured) >= 2, f"colorize wrote {len(coloured)} LAS sweeps, expected at least 2")
    for las_path in coloured:
        points += compare_las_with_pcd(las_path, out / "colour_pcd" / f"{las_path.stem}.pcd", True)
    print(f"laspy read {len(sweeps)} sweeps and {len(coloured)} coloured sweeps ({points} points) "
          f"as our PCDs have them", flush=True)

    # 2. laspy's LAS read by us: fuse on a coloured sweep, in LAS 1.4 format 7 and 1.2 format 3.
    pcd_path = out / "colour_pcd" / f"{coloured[0].stem}.pcd"
    pcd = read_pcd(pcd_path)
    scales, offsets = (0.0002, 0.0002, 0.0001), (-3.5, 10.25, -1.0)
    write_laspy(out / "laspy_f7.las", pcd, "1.4", 7, scales, offsets)
    write_laspy(out / "laspy_f3.las", pcd, "1.2", 3, scales, offsets)
    for name in ("laspy_f7.las", "laspy_f3.las", pcd_path):
        run(tool, "fuse", out / name if isinstance(name, str) else name, "--radius", "0.05",
            "--out", out / f"fused_{pathlib.Path(name).stem}.pcd", "--quiet")
    f7 = read_pcd(out / "fused_laspy_f7.pcd")
    f3 = read_pcd(out / "fused_laspy_f3.pcd")
    fp = read_pcd(out / f"fused_{pcd_path.stem}.pcd")
    check(len(f7) == len(fp) == len(pcd), f"fused point counts {len(f7)} (LAS) {len(fp)} (PCD) {len(pcd)} (in)")
    check(f7.tobytes() == f3.tobytes(), "fuse gives different clouds for laspy's format 7 and format 3 files")
    xyz_err = max(float(np.abs(f7[c].astype(np.float64) - fp[c]).max()) for c in "xyz")
    check(xyz_err <= 0.0001 + 1e-5, f"laspy's coordinates (scale 0.2/0.1 mm) read {xyz_err * 1e3:.4f} mm off")
    check(np.array_equal(f7["time"], fp["time"]), "laspy's GPS time does not read back as the point's time")
    check(np.array_equal(f7["intensity"], fp["intensity"]), "laspy's intensity does not read back as ours")
    same = np.mean(f7["rgb"].view("<u4") == fp["rgb"].view("<u4"))
    check(same >= 0.99, f"fused colours from laspy's LAS equal those from our PCD at {same:.4f} of points")
    print(f"fuse on laspy's LAS (format 7 and 3): {len(f7)} points, coordinates within {xyz_err * 1e3:.4f} mm, "
          f"fused colour equal to the PCD's at {100 * same:.2f}% of points", flush=True)

    # 3. register on laspy's LAS (1.4 format 7 and 1.2 format 1, row/col as laspy's extra
    #    bytes) against register on our PCDs of the same two sweeps, in the robot's frame.
    run(tool, "sweeps", a.log, "--out", out / "base_pcd", "--frame", "base", "--no-images", "--quiet", codes=(0, 4))
    base = sorted((out / "base_pcd").glob("sweep_*.pcd"))[:2]
    check(len(base) == 2, "need two sweeps to register")
    las_pair = []
    for k, (path, version, pf) in enumerate(zip(base, ("1.4", "1.2"), (7, 1))):
        dst = out / f"laspy_base_{k}.las"
        write_laspy(dst, read_pcd(path), version, pf, (0.001, 0.001, 0.001), (0.0, 0.0, 0.0))
        las_pair.append(dst)
    rl = run(tool, "register", *las_pair, "--out", out / "register_las.tum", "--quiet", codes=(0, 1, 6))
    rp = run(tool, "register", *base, "--out", out / "register_pcd.tum", "--quiet", codes=(0, 1, 6))
    check(rl.returncode == rp.returncode, f"register exits {rl.returncode} on LAS, {rp.returncode} on PCD")
    tl, tp = read_tum(out / "register_las.tum"), read_tum(out / "register_pcd.tum")
    check(sorted(tl) == sorted(tp) and 1 in tp, f"placed clouds differ: LAS {sorted(tl)}, PCD {sorted(tp)}")
    if 1 in tl and 1 in tp:
        dt = float(np.linalg.norm(tl[1][:3] - tp[1][:3]))
        da = quat_angle_deg(tl[1][3:], tp[1][3:])
        check(dt < 0.005 and da < 0.1, f"register on LAS is {dt * 1e3:.2f} mm, {da:.3f} deg from register on PCD")
        print(f"register on laspy's LAS: second pose {dt * 1e3:.3f} mm, {da:.4f} deg from the PCDs'", flush=True)

    if FAILURES:
        sys.exit(f"FAILED: {len(FAILURES)} checks")
    print("all LAS checks passed")


if __name__ == "__main__":
    main()
