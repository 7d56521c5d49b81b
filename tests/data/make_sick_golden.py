#!/usr/bin/env python3
"""Writes sick_stream_golden.bin: a host-side SICK byte stream (see README.md).

An independent implementation of the reference's CRC, so the golden file also checks the C++ one.
Deterministic: rerun only to change the stream on purpose (and update the test's counts)."""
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
out += b"\x06" + frame(0xA0, [0x00], 0x10)                       # mode change ok
out += b"\x06" + frame(0xBB, [0x01, 0xB4, 0x00, 0x32, 0x00], 0x10)  # variant 180 / 0.5
cfg = [0] * 34
cfg[5], cfg[6] = 0x03, 0x01
out += b"\x06" + frame(0xF4, cfg, 0x10)                          # config: mode 3, mm
out += b"\x06" + frame(0xA0, [0x00], 0x10)                       # stream started


def scan():
    vals = [(rng.randrange(300, 16000)) | (rng.randrange(4) << 14) for _ in range(361)]
    return frame(0xB0, struct.pack("<H", 361 | 0x4000) + struct.pack("<361H", *vals), 0x10)


out += scan()
bad = bytearray(scan())
bad[400] ^= 0x5A
out += bad                                                     # a corrupted scan
out += bytes(rng.choice(clean) for _ in range(30))             # a garbage burst
out += scan()
out += scan()
open(sys.argv[1] if len(sys.argv) > 1 else "sick_stream_golden.bin", "wb").write(out)
