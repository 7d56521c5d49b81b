#!/usr/bin/env python3
"""Writes powercube_stream_golden.bin: module 11's replies to a bring-up (see README.md).

Independent BCC and escaping, so the golden file also checks the C++ codec. Deterministic."""
import struct
import sys


def wire(id_, data, from_module=True, corrupt_bcc=False):
    h0 = (0x08 if from_module else 0x04) | (id_ >> 3)
    h1 = ((id_ & 7) << 5) | len(data)
    s = (h0 + h1 + sum(data)) & 0xFFFF
    bcc = (s + (s >> 8)) & 0xFF
    if corrupt_bcc:
        bcc ^= 0x01
    out = bytearray([0x02])
    for b in [h0, h1] + list(data) + [bcc]:
        if b in (0x02, 0x03, 0x10):
            out += bytes([0x10, b + 0x80])
        else:
            out.append(b)
    out.append(0x03)
    return bytes(out)


f32 = lambda v: list(struct.pack("<f", v))
u32 = lambda v: list(struct.pack("<I", v))
out = bytearray(b"\x55\xAA")
out += wire(11, [0x00])                                  # reset echo
out += wire(11, [0x01])                                  # home echo
out += wire(11, [0x0A, 0x27] + u32(0x2 | 0x8000))        # state: home ok, ramp end
out += b"\x99\x98\x97"                                   # garbage
out += wire(11, [0x08, 0x4F, 0x64])                      # set ramp velocity
out += wire(11, [0x08, 0x50, 0x64], corrupt_bcc=True)    # bad BCC
out += wire(11, [0x08, 0x50, 0x64])                      # set ramp acceleration
out += wire(11, [0x0B, 0x04, 0x64])                      # FRAMP accepted
out += wire(11, [0x0A, 0x62] + f32(-0.25) + [0x10, 0x00])[:6]  # cut (no ETX)
out += wire(11, [0x0A, 0x62] + f32(-0.25) + [0x10, 0x00])  # extended state, motion
out += wire(11, [0x0A, 0x3C] + f32(0.125))               # position
open(sys.argv[1] if len(sys.argv) > 1 else "powercube_stream_golden.bin", "wb").write(out)
