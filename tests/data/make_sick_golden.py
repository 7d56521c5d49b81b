#!/usr/bin/env python3
"""Writes sick_stream_golden.bin: a host-side SICK byte stream (see README.md), and
sick_stream_golden.expected: what lasercamd must publish when the stream answers its bring-up.

An independent implementation of the reference's CRC, so the golden file also checks the C++ one.
The expected decodes are the values this script put into the scans, never a decode of the stream.
Deterministic: rerun only to change the stream on purpose (and update the tests' counts).
Usage: make_sick_golden.py [STREAM.bin [EXPECTED]]"""
import random
import struct
import sys


def crc16(data):
    crc, prev = 0, 0
    for b in data:
        p, prev = prev, b
        if crc & 0x8000:
            crc = ((crc & 0x7FFF) << 1) ^ 0x8005
        else:
            crc = crc << 1
        crc = (crc ^ (b | (p << 8))) & 0xFFFF
    return crc


def frame(cmd, data, status, adr=0x80):
    body = bytes([cmd]) + bytes(data) + bytes([status])
    f = bytes([0x02, adr]) + struct.pack("<H", len(body)) + body
    return f + struct.pack("<H", crc16(f))


rng = random.Random(42)
clean = [b for b in range(256) if b not in (0x02, 0x06, 0x15)]
out = bytearray(bytes([0x11, 0x22, 0x33, 0xFF, 0x00]))
reply_ends = []  # where each ACK + reply ends: the answers to stop, variant, config, start
out += b"\x06" + frame(0xA0, [0x00], 0x10)                       # mode change ok
reply_ends.append(len(out))
out += b"\x06" + frame(0xBB, [0x01, 0xB4, 0x00, 0x32, 0x00], 0x10)  # variant 180 / 0.5
reply_ends.append(len(out))
cfg = [0] * 34
cfg[5], cfg[6] = 0x03, 0x01
out += b"\x06" + frame(0xF4, cfg, 0x10)                          # config: mode 3, mm
reply_ends.append(len(out))
out += b"\x06" + frame(0xA0, [0x00], 0x10)                       # stream started
reply_ends.append(len(out))

# Measuring mode 3: 14 range bits (mm here), the 2 reflector bits above them.
RANGE_BITS = 14
good_scans = []  # the values of each scan that reaches the host intact


def scan():
    vals = [(rng.randrange(300, 16000)) | (rng.randrange(4) << 14) for _ in range(361)]
    return vals, frame(0xB0, struct.pack("<H", 361 | 0x4000) + struct.pack("<361H", *vals), 0x10)


vals, f = scan()
out += f
good_scans.append(vals)
_, f = scan()
bad = bytearray(f)
bad[400] ^= 0x5A
out += bad                                                     # a corrupted scan
out += bytes(rng.choice(clean) for _ in range(30))             # a garbage burst
for _ in range(2):
    vals, f = scan()
    out += f
    good_scans.append(vals)
open(sys.argv[1] if len(sys.argv) > 1 else "sick_stream_golden.bin", "wb").write(out)

PER_LINE = 10
lines = [
    "# What lasercamd publishes when sick_stream_golden.bin answers its bring-up (written by",
    "# make_sick_golden.py from the values it put into the stream; do not edit by hand).",
    "#   reply END        the k-th ACK + reply ends at byte END: the answers to stop-stream,",
    "#                    variant, read-config and start-stream, in that order",
    "#   variant DEG CDEG the scan variant (field of view, resolution)",
    "#   crc_errors N     telegrams spoilt on the line (dropped, counted)",
    "#   scan COUNT UNITS a scan to publish, then COUNT values RANGE:REFLECTOR (range in UNITS,",
    "#                    reflector bits 0..3), %d a line" % PER_LINE,
]
lines += ["reply %d" % e for e in reply_ends]
lines.append("variant 180 50")
lines.append("crc_errors 1")
for vals in good_scans:
    lines.append("scan %d mm" % len(vals))
    cells = ["%d:%d" % (v & ((1 << RANGE_BITS) - 1), v >> RANGE_BITS) for v in vals]
    for i in range(0, len(cells), PER_LINE):
        lines.append(" ".join(cells[i:i + PER_LINE]))
open(sys.argv[2] if len(sys.argv) > 2 else "sick_stream_golden.expected", "w").write("\n".join(lines) + "\n")
