#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpora that are made rather than copied: camera socket
streams (docs/camera-socket.md), PCD in its three encodings (binary_compressed with a real
LZF stream: literal runs and back references, as PCL's lzfDecompress reads them), PLY in
its three formats, calibration YAML as ws::write_calibration writes it, and TOML seeds
copied from the tree (daemon configs, scenes, the rig). Deterministic; run from the root:
    python3 tests/fuzz/make_corpus.py
"""
import os
import shutil
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def put(folder, name, data):
    d = os.path.join(ROOT, folder)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


# ---- camera socket -------------------------------------------------------------------
def cam_header(seq, w, h, payload, expo_start=123456789, expo=8000, fourcc=0x47504A4D):
    return (b"LCAM" + struct.pack("<HHIIIIqiIII", 1, 48, seq, w, h, fourcc, expo_start, expo, 0,
                                  len(payload), 0) + payload)


jpeg = bytes([0xFF, 0xD8, 0xFF, 0xE0]) + bytes(range(32)) + bytes([0xFF, 0xD9])
cam = "tests/fuzz/corpus/camera_socket"
put(cam, "two_frames.bin", bytes([7]) + cam_header(1, 640, 480, jpeg) + cam_header(2, 640, 480, jpeg))
put(cam, "gap_and_partial.bin", bytes([0]) + cam_header(5, 320, 240, jpeg) + cam_header(9, 320, 240, jpeg)[:30])
put(cam, "empty_payload.bin", bytes([47]) + cam_header(0, 1, 1, b""))
put(cam, "bad_version.bin", bytes([255]) + cam_header(3, 64, 48, jpeg).replace(b"LCAM\x01", b"LCAM\x02", 1))

# ---- PCD -----------------------------------------------------------------------------
pts = [(0.5 * i, -0.25 * i, 1.0 + 0.1 * i, float(i % 4), (i * 40) << 16 | (255 - i * 9) << 8 | 7,
        0.1 * i, i // 3, i % 3) for i in range(9)]
pts[4] = (float("nan"),) + pts[4][1:]  # a missing point in an organised cloud
fields = [("x", 4, "F"), ("y", 4, "F"), ("z", 4, "F"), ("intensity", 4, "F"), ("rgb", 4, "U"),
          ("weight", 4, "F"), ("row", 2, "U"), ("col", 2, "U")]
fmt = {("F", 4): "f", ("U", 4): "I", ("U", 2): "H"}


def pcd_header(data, width, height, flds=fields, comment="# lasercam grid 3 3\n"):
    return ("# .PCD v0.7 - Point Cloud Data file format\n" + comment + "VERSION 0.7\n" +
            "FIELDS " + " ".join(f[0] for f in flds) + "\n" +
            "SIZE " + " ".join(str(f[1]) for f in flds) + "\n" +
            "TYPE " + " ".join(f[2] for f in flds) + "\n" +
            "COUNT " + " ".join("1" for _ in flds) + "\n" +
            f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\n" +
            f"POINTS {width * height}\nDATA {data}\n").encode()


def pack_point(p, flds=fields):
    return b"".join(struct.pack("<" + fmt[(f[2], f[1])], v) for f, v in zip(flds, p))


def lzf(data):
    """LZF stream: back references to an earlier 3+ byte match within 8 KiB, else literal
    runs of up to 32 bytes (control byte < 32: run of control+1 bytes)."""
    out, lit, i = bytearray(), bytearray(), 0

    def flush():
        while lit:
            run = lit[:32]
            out.append(len(run) - 1)
            out.extend(run)
            del lit[:32]

    while i < len(data):
        best_len, best_off = 0, 0
        for j in range(max(0, i - 8191), i):
            n = 0
            while i + n < len(data) and data[j + n] == data[i + n] and n < 264:
                n += 1
            if n > best_len:
                best_len, best_off = n, i - j - 1
        if best_len >= 3:
            flush()
            length = best_len - 2
            if length < 7:
                out.append((length << 5) | (best_off >> 8))
            else:
                out.append((7 << 5) | (best_off >> 8))
                out.append(length - 7)
            out.append(best_off & 0xFF)
            i += best_len
        else:
            lit.append(data[i])
            i += 1
    flush()
    return bytes(out)


def soa(points, flds=fields):
    """binary_compressed stores the fields one after the other (all x, then all y, ...)."""
    return b"".join(struct.pack("<" + fmt[(f[2], f[1])], p[k]) for k, f in enumerate(flds) for p in points)


def fmt_ascii(v):
    return "nan" if v != v else repr(v)


put("tests/fuzz_files/corpus/pcd_ascii", "organised.pcd",
    pcd_header("ascii", 3, 3) + "".join(" ".join(fmt_ascii(v) for v in p) + "\n" for p in pts).encode())
xyz = [("x", 4, "F"), ("y", 4, "F"), ("z", 4, "F")]
put("tests/fuzz_files/corpus/pcd_ascii", "xyz.pcd",
    pcd_header("ascii", 4, 1, xyz, "") + b"1 2 3\n4 5 6\n-1 -2 -3\n0 0 0\n")
put("tests/fuzz_files/corpus/pcd_binary", "organised.pcd",
    pcd_header("binary", 3, 3) + b"".join(pack_point(p) for p in pts))
put("tests/fuzz_files/corpus/pcd_binary", "xyz.pcd",
    pcd_header("binary", 4, 1, xyz, "") + b"".join(struct.pack("<fff", *p[:3]) for p in pts[:4]))
for name, points, flds, w, h in (("organised.pcd", pts, fields, 3, 3),
                                 ("xyz.pcd", [p[:3] for p in pts[:4]], xyz, 4, 1)):
    raw = soa(points, flds)
    comp = lzf(raw)
    put("tests/fuzz_files/corpus/pcd_binary_compressed", name,
        pcd_header("binary_compressed", w, h, flds, "" if h == 1 else "# lasercam grid 3 3\n") +
        struct.pack("<II", len(comp), len(raw)) + comp)

# ---- PLY -----------------------------------------------------------------------------
ply_props = ("property float x\nproperty float y\nproperty float z\nproperty uchar red\n"
             "property uchar green\nproperty uchar blue\nproperty float intensity\n"
             "property float weight\nproperty ushort row\nproperty ushort col\n"
             "property double time\nproperty ushort capture\n")
vert = [(0.5 * i, -0.25 * i, 1 + 0.1 * i, 40 * i, 255 - 9 * i, 7, float(i % 4), 0.1 * i, i // 3,
         i % 3, 0.01 * i, 1) for i in range(6)]


def ply_header(fmt_name):
    return (f"ply\nformat {fmt_name} 1.0\ncomment lasercam grid 2 3\nobj_info made by hand\n"
            f"element vertex {len(vert)}\n{ply_props}element face 2\n"
            "property list uchar int vertex_indices\nend_header\n").encode()


put("tests/fuzz_files/corpus/ply", "ascii.ply", ply_header("ascii") +
    "".join(" ".join(str(v) for v in p) + "\n" for p in vert).encode() + b"3 0 1 2\n3 3 4 5\n")
for fmt_name, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
    body = b"".join(struct.pack(e + "fffBBBffHHdH", *p) for p in vert)
    faces = struct.pack(e + "Biii", 3, 0, 1, 2) + struct.pack(e + "Biii", 3, 3, 4, 5)
    put("tests/fuzz_files/corpus/ply", fmt_name + ".ply", ply_header(fmt_name) + body + faces)
put("tests/fuzz_files/corpus/ply", "xyz_double.ply",
    b"ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
    b"property double z\nend_header\n1 2 3\n4 5 nan\n")


# ---- calibration YAML ----------------------------------------------------------------
def mat(name, rows, cols, values):
    return (f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ " +
            ", ".join(repr(float(v)) for v in values) + " ]\n")


K = mat("camera_matrix", 3, 3, [521.3, 0, 322.4, 0, 519.8, 241.7, 0, 0, 1])
D = mat("distortion_coefficients", 1, 5, [-0.118, 0.061, 0.0006, -0.0004, 0.0])
T = mat("T_camera_arm", 4, 4, [0, -1, 0, 0.012, 0, 0, -1, 0.19, 1, 0, 0, -0.025, 0, 0, 0, 1])
common = "%YAML:1.0\n---\n" + K + D + "image_width: 640\nimage_height: 480\n" + T
put("tests/fuzz_files/corpus/calibration", "pnp.yaml", common +
    "method: pnp\nrms_px: 0.84\nheldout_rms_px: 0.91\nn_correspondences: 24\n")
put("tests/fuzz_files/corpus/calibration", "homography.yaml", common +
    "method: homography\nrms_px: 1.5\nheldout_rms_px: 1.9\nn_correspondences: 8\n" +
    mat("homography", 3, 3, [1.01, 0.002, -3.1, -0.004, 0.99, 2.2, 1e-6, -2e-6, 1]) +
    "focal_px: 500.\nvirtual_image_width: 640\nvirtual_image_height: 480\n"
    "virtual_cx: 320.\nvirtual_cy: 240.\n")
put("tests/fuzz_files/corpus/calibration", "truth.yaml", common +
    mat("T_arm_laser", 4, 4, [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.1, 0, 0, 0, 1]))

# ---- TOML, copied from the tree --------------------------------------------------------
for src, dst in (("daemon/lasercamd.example.toml", "daemon_config/example.toml"),
                 ("sim/lasercamd-sim.toml", "daemon_config/sim.toml"),
                 ("sim/scenes/robot.toml", "rig/robot.toml")):
    os.makedirs(os.path.dirname(os.path.join(ROOT, "tests/fuzz_config/corpus", dst)), exist_ok=True)
    shutil.copyfile(os.path.join(ROOT, src), os.path.join(ROOT, "tests/fuzz_config/corpus", dst))
for scene in ("calibration-room", "chessboard", "corridor-loop", "occlusion", "outdoor-yard"):
    os.makedirs(os.path.join(ROOT, "tests/fuzz_config/corpus/scene"), exist_ok=True)
    shutil.copyfile(os.path.join(ROOT, f"sim/scenes/{scene}.toml"),
                    os.path.join(ROOT, f"tests/fuzz_config/corpus/scene/{scene}.toml"))
put("tests/fuzz_config/corpus/rig", "bare.toml",
    "T_arm_laser = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]\n"
    "tilt_axis = [0, 1, 0]\nfov_deg = 100\nresolution_cdeg = 25\nmeasuring_mode = 3\n"
    "units = \"cm\"\ntilt_min_deg = -35\ntilt_max_deg = 15\nlaser_model = \"LMS291\"\n")
