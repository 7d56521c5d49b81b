#!/usr/bin/env python3
"""Writes the mapping scenes of sim/scenes/ that are too long to keep by hand:
repeated-hall.toml, long-corridor.toml, loop.toml and floor.toml (docs/simulator.md).

    python3 sim/scenes/gen/gen_scenes.py            # rewrites the four files
    python3 sim/scenes/gen/gen_scenes.py --check    # exits 1 if a file differs from its output

Standard library only. Each scene is a list of walls (2D segments with door gaps, extruded
to a height), boxes and a robot path given as waypoints. The path is sampled per segment at
steps of 1.5-2.5 m; headings follow the direction of travel, relaxed until no two poses
differ by more than 18 degrees (the robot turns while it moves). Before writing, every pose
is checked to be at least 0.45 m from every wall and box, every step between poses to stay
clear of walls (it passes through door openings), and the step and turn limits to hold;
a scene that breaks one is not written.
"""

import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.dirname(HERE)
BASE_Z = 0.8          # the tilt axis above the floor (as in corridor-loop.toml)
MAX_TURN_DEG = 19.5   # between consecutive poses (the scenes promise at most 20)
MIN_STEP, MAX_STEP = 1.5, 2.5
CLEARANCE = 0.45


def fmt(v):
    return "%.3f" % v


def vec(*xs):
    return "[" + ", ".join(fmt(x) for x in xs) + "]"


class Scene:
    def __init__(self, name, comment, seed, height):
        self.name = name
        self.comment = comment
        self.seed = seed
        self.height = height
        self.walls = []      # (x0, y0, x1, y1, height, colour, texture, name, z0)
        self.boxes = []      # (name, cx, cy, cz, sx, sy, sz, yaw_deg, colour, texture)
        self.planes = []     # raw planes (floor, ceilings, panels): dicts
        self.poses = []      # (x, y, yaw_deg, gain, wb)
        self.odometry = None
        self.extra = ""

    # A wall from (x0, y0) to (x1, y1), with door openings [(s_from, s_to, door_height)] given
    # as distances along it; a lintel closes each door above door_height.
    def wall(self, name, x0, y0, x1, y1, colour, texture=None, doors=(), height=None):
        h = self.height if height is None else height
        length = math.hypot(x1 - x0, y1 - y0)
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        cuts = [0.0]
        for a, b, _ in sorted(doors):
            cuts += [a, b]
        cuts.append(length)
        for i in range(0, len(cuts), 2):
            a, b = cuts[i], cuts[i + 1]
            if b - a > 1e-6:
                self.walls.append((x0 + ux * a, y0 + uy * a, x0 + ux * b, y0 + uy * b, h, colour,
                                   texture, "%s-%d" % (name, i // 2), 0.0))
        for k, (a, b, dh) in enumerate(sorted(doors)):
            if dh < h:
                self.walls.append((x0 + ux * a, y0 + uy * a, x0 + ux * b, y0 + uy * b, h - dh,
                                   colour, texture, "%s-lintel%d" % (name, k), dh))

    def box(self, name, cx, cy, sx, sy, sz, colour, yaw=0.0, texture=None, cz=None):
        self.boxes.append((name, cx, cy, sz / 2 if cz is None else cz, sx, sy, sz, yaw, colour,
                           texture))

    def plane(self, name, center, normal, u_axis, size, colour, texture=None):
        self.planes.append(dict(name=name, center=center, normal=normal, u_axis=u_axis,
                                size=size, colour=colour, texture=texture))

    # ------------------------------------------------------------------------------------
    # The path.
    # steps > 0: that many equal steps along the whole polyline (corners are cut by the
    # chords); else each segment is cut into steps of about `step`.
    # end_heading_deg: the last pose's heading (unwrapped from the first's), e.g. 360 for a
    # loop that ends facing the way it began.
    def path(self, waypoints, step=2.0, lights=None, steps=0, end_heading_deg=None):
        pts = [waypoints[0]]
        if steps > 0:
            waypoints = chamfer(waypoints)
            lengths = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(waypoints, waypoints[1:])]
            total = sum(lengths)
            for k in range(1, steps + 1):
                d = total * k / steps
                for (a, b), L in zip(zip(waypoints, waypoints[1:]), lengths):
                    if d <= L + 1e-9:
                        f = d / L if L > 0 else 0.0
                        pts.append((a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f))
                        break
                    d -= L
        for (ax, ay), (bx, by) in zip(waypoints, waypoints[1:]) if steps <= 0 else ():
            length = math.hypot(bx - ax, by - ay)
            n = max(1, round(length / step))
            for i in range(1, n + 1):
                pts.append((ax + (bx - ax) * i / n, ay + (by - ay) * i / n))
        # Headings: the direction of the step that leaves each pose (the last keeps the
        # previous), unwrapped, then relaxed until no turn exceeds the limit.
        dirs = []
        for i in range(len(pts)):
            j = min(i, len(pts) - 2)
            dirs.append(math.atan2(pts[j + 1][1] - pts[j][1], pts[j + 1][0] - pts[j][0]))
        for i in range(1, len(dirs)):
            while dirs[i] - dirs[i - 1] > math.pi:
                dirs[i] -= 2 * math.pi
            while dirs[i] - dirs[i - 1] < -math.pi:
                dirs[i] += 2 * math.pi
        if end_heading_deg is not None:
            dirs[-1] = dirs[0] + math.radians(end_heading_deg)
        lim = math.radians(MAX_TURN_DEG)
        h = dirs[:]
        for _ in range(20000):
            worst = 0.0
            for i in range(len(h) - 1):
                d = h[i + 1] - h[i]
                if abs(d) > lim:
                    excess = (abs(d) - lim) * (1 if d > 0 else -1)
                    # The first pose, and the last when its heading is given, stay put.
                    pin_a = i == 0
                    pin_b = i + 1 == len(h) - 1 and end_heading_deg is not None
                    wa = 0.0 if pin_a else (1.0 if pin_b else 0.5)
                    h[i] += excess * wa
                    h[i + 1] -= excess * (1.0 - wa) if not pin_b else 0.0
                    worst = max(worst, abs(d))
            if worst == 0.0:
                break
        for i, (x, y) in enumerate(pts):
            gain, wb = lights(i, x, y) if lights else (1.0, (1.0, 1.0, 1.0))
            self.poses.append((x, y, math.degrees(h[i]), gain, wb))

    # ------------------------------------------------------------------------------------
    # Checks (2D: walls are segments, boxes rectangles; poses at BASE_Z see everything).
    def _box_corners(self, b):
        _, cx, cy, _, sx, sy, _, yaw, _, _ = b
        c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
        out = []
        for dx, dy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            px, py = dx * sx / 2, dy * sy / 2
            out.append((cx + c * px - s * py, cy + s * px + c * py))
        return out

    def _segments(self):
        segs = [(w[0], w[1], w[2], w[3], w[7]) for w in self.walls if w[8] < BASE_Z]
        for b in self.boxes:
            if b[3] - b[6] / 2 > BASE_Z + 0.3:  # hanging above the laser: not an obstacle
                continue
            cs = self._box_corners(b)
            for i in range(4):
                segs.append((cs[i][0], cs[i][1], cs[(i + 1) % 4][0], cs[(i + 1) % 4][1], b[0]))
        return segs

    def check(self):
        segs = self._segments()
        problems = []
        for k, (x, y, _, _, _) in enumerate(self.poses):
            for (ax, ay, bx, by, name) in segs:
                d = point_segment(x, y, ax, ay, bx, by)
                if d < CLEARANCE:
                    problems.append("pose %d at (%.2f, %.2f) is %.2f m from %s" % (k, x, y, d, name))
            for b in self.boxes:
                if inside(x, y, self._box_corners(b)):
                    problems.append("pose %d is inside box %s" % (k, b[0]))
        for k in range(1, len(self.poses)):
            (x0, y0, h0, _, _), (x1, y1, h1, _, _) = self.poses[k - 1], self.poses[k]
            step = math.hypot(x1 - x0, y1 - y0)
            if not MIN_STEP - 1e-9 <= step <= MAX_STEP + 1e-9:
                problems.append("step %d -> %d is %.2f m" % (k - 1, k, step))
            if abs(h1 - h0) > 20.0:
                problems.append("turn %d -> %d is %.1f deg" % (k - 1, k, h1 - h0))
            for (ax, ay, bx, by, name) in segs:
                if segments_cross(x0, y0, x1, y1, ax, ay, bx, by):
                    problems.append("step %d -> %d crosses %s" % (k - 1, k, name))
        return problems

    # ------------------------------------------------------------------------------------
    def toml(self):
        out = []
        for line in self.comment.strip().splitlines():
            out.append("# " + line if line else "#")
        out.append("# Generated by sim/scenes/gen/gen_scenes.py: edit the script, not this file.")
        out.append('rig = "robot.toml"')
        out.append("seed = %d" % self.seed)
        out.append("")
        if self.odometry:
            out.append("[odometry]")
            for k, v in self.odometry:
                out.append("%s = %s" % (k, v))
            out.append("")
        out.append(self.extra)
        for (x, y, yaw, gain, wb) in self.poses:
            out.append("[[pose]]")
            out.append("translation = %s" % vec(x, y, BASE_Z))
            out.append("rpy_deg = %s" % vec(0.0, 0.0, yaw))
            out.append("gain = %.2f" % gain)
            out.append("white_balance = [%.2f, %.2f, %.2f]" % wb)
            out.append("")
        for p in self.planes:
            out.append("[[plane]]")
            out.append('name = "%s"' % p["name"])
            out.append("center = %s" % vec(*p["center"]))
            out.append("normal = %s" % vec(*p["normal"]))
            out.append("u_axis = %s" % vec(*p["u_axis"]))
            out.append("size = %s" % vec(*p["size"]))
            out.append("colour = [%.2f, %.2f, %.2f]" % p["colour"])
            if p["texture"]:
                out.append("texture = %s" % p["texture"])
            out.append("")
        for (x0, y0, x1, y1, h, colour, texture, name, z0) in self.walls:
            length = math.hypot(x1 - x0, y1 - y0)
            ux, uy = (x1 - x0) / length, (y1 - y0) / length
            out.append("[[plane]]")
            out.append('name = "%s"' % name)
            out.append("center = %s" % vec((x0 + x1) / 2, (y0 + y1) / 2, z0 + h / 2))
            out.append("normal = %s" % vec(-uy, ux, 0.0))
            out.append("u_axis = %s" % vec(ux, uy, 0.0))
            out.append("size = %s" % vec(length, h))
            out.append("colour = [%.2f, %.2f, %.2f]" % colour)
            if texture:
                out.append("texture = %s" % texture)
            out.append("")
        for (name, cx, cy, cz, sx, sy, sz, yaw, colour, texture) in self.boxes:
            out.append("[[box]]")
            out.append('name = "%s"' % name)
            out.append("center = %s" % vec(cx, cy, cz))
            out.append("size = %s" % vec(sx, sy, sz))
            out.append("yaw_deg = %.1f" % yaw)
            out.append("colour = [%.2f, %.2f, %.2f]" % colour)
            if texture:
                out.append("texture = %s" % texture)
            out.append("")
        return "\n".join(out).rstrip() + "\n"


# Cuts each sharp corner (a turn above 50 degrees) by 0.8 m on both sides, so that chords of
# equal arc length round it stay long enough.
def chamfer(wps, cut=0.8, min_turn_deg=50.0):
    out = [wps[0]]
    for i in range(1, len(wps) - 1):
        a, b, c = wps[i - 1], wps[i], wps[i + 1]
        h1 = math.atan2(b[1] - a[1], b[0] - a[0])
        h2 = math.atan2(c[1] - b[1], c[0] - b[0])
        turn = abs((h2 - h1 + math.pi) % (2 * math.pi) - math.pi)
        l1, l2 = math.hypot(b[0] - a[0], b[1] - a[1]), math.hypot(c[0] - b[0], c[1] - b[1])
        if math.degrees(turn) > min_turn_deg and l1 > 2 * cut and l2 > 2 * cut:
            out.append((b[0] - cut * math.cos(h1), b[1] - cut * math.sin(h1)))
            out.append((b[0] + cut * math.cos(h2), b[1] + cut * math.sin(h2)))
        else:
            out.append(b)
    out.append(wps[-1])
    return out


def point_segment(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / L2))
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


def segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
    def orient(px, py, qx, qy, rx, ry):
        return (qx - px) * (ry - py) - (qy - py) * (rx - px)
    d1 = orient(cx, cy, dx, dy, ax, ay)
    d2 = orient(cx, cy, dx, dy, bx, by)
    d3 = orient(ax, ay, bx, by, cx, cy)
    d4 = orient(ax, ay, bx, by, dx, dy)
    return d1 * d2 < 0 and d3 * d4 < 0


def inside(x, y, poly):
    sign = None
    for i in range(len(poly)):
        (ax, ay), (bx, by) = poly[i], poly[(i + 1) % len(poly)]
        s = (bx - ax) * (y - ay) - (by - ay) * (x - ax) > 0
        if sign is None:
            sign = s
        elif s != sign:
            return False
    return True


def floor_and_ceiling(s, x0, y0, x1, y1, floor_colour, ceiling_colour, name=""):
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    s.plane(name + "floor", (cx, cy, 0.0), (0, 0, 1), (1, 0, 0), (x1 - x0, y1 - y0), floor_colour,
            '{ kind = "noise", period = 0.6, amplitude = 0.15 }')
    s.plane(name + "ceiling", (cx, cy, s.height), (0, 0, -1), (1, 0, 0), (x1 - x0, y1 - y0),
            ceiling_colour)


NOISE = '{ kind = "noise", period = %.2f, amplitude = %.2f }'


# ----------------------------------------------------------------------------------------
def repeated_hall():
    s = Scene("repeated-hall",
              """A 30 x 12 m hall whose structure repeats every 3.2 m: two rows of pillars (y = 4 and
y = 8) and shelf bays along both long walls, all alike, at a period close to the 2 m step
between sweeps. The robot drives east and the laser looks forward (180 deg), so the plain
west wall stays behind it; the east end opens onto an empty loading bay whose far wall
(x = 48) is beyond the laser's 16 m (mode 0x03 in mm) from every pose: along the hall the
period is all the sweeps see. 14 sweeps along the hall, steps of 2 m with a little weave.""", 41, 5.0)
    grey = (0.62, 0.62, 0.60)
    floor_and_ceiling(s, 0, 0, 48, 12, (0.45, 0.45, 0.44), (0.85, 0.85, 0.85))
    s.wall("west", 0, 12, 0, 0, grey)
    s.wall("bay-east", 48, 0, 48, 12, grey)
    s.wall("south", 0, 0, 48, 0, grey)
    s.wall("north", 48, 12, 0, 12, grey)
    for i in range(10):
        x = 1.6 + 3.2 * i
        for row, y in (("s", 4.0), ("n", 8.0)):
            s.box("pillar-%s%d" % (row, i), x, y, 0.4, 0.4, 5.0, (0.55, 0.55, 0.58))
        if i < 9:
            for side, y in (("s", 0.35), ("n", 11.65)):
                s.box("shelf-%s%d" % (side, i), x, y, 2.4, 0.6, 2.2, (0.35, 0.38, 0.45),
                      texture='{ kind = "stripes", period = 0.4, colour2 = [0.30, 0.33, 0.40] }')
    weave = [0.0, 0.12, -0.08, 0.1, -0.12, 0.05, 0.1, -0.1, 0.08, -0.05, 0.12, -0.1, 0.05, 0.0]
    wps = [(2.0 + 2.0 * k, 6.0 + 0.5 * weave[k]) for k in range(14)]
    s.path(wps, step=2.0, lights=lambda i, x, y: (1.0 + 0.08 * math.sin(i * 0.9),
                                                   (1.0, 1.0, 1.0)))
    # Odometry at 2 %, for the case with a motion prior (lasercam map --no-odometry for the
    # case without).
    s.odometry = [("rate_hz", "10.0"), ("drift_translation", "0.02"),
                  ("drift_yaw_deg_per_m", "0.25"), ("noise_m", "0.003"), ("noise_deg", "0.1"),
                  ("seed", "4702")]
    return s


def long_corridor():
    s = Scene("long-corridor",
              """A 50 m corridor, 2.5 m wide and 2.6 m high, with almost nothing along it: plain walls and
two door recesses (1.1 m wide, 0.35 m deep) at x = 17 and x = 34 on the north side.
20 sweeps along it heading east, 2.2 m apart: along the corridor the sweeps constrain
little; the east end wall comes within the laser's 16 m only for the last six (x >= 34).
No odometry.""", 43, 2.6)
    floor_and_ceiling(s, 0, 0, 50, 2.5, (0.48, 0.46, 0.42), (0.90, 0.90, 0.90))
    wallc = (0.70, 0.68, 0.62)
    tex = NOISE % (0.8, 0.06)
    s.wall("south", 0, 0, 50, 0, wallc, tex)
    recesses = [(17.0, 18.1), (34.0, 35.1)]
    s.wall("north", 50, 2.5, 0, 2.5, wallc, tex,
           doors=[(50 - b, 50 - a, 2.1) for a, b in recesses])
    for k, (a, b) in enumerate(recesses):
        s.wall("recess%d-back" % k, b, 2.85, a, 2.85, (0.45, 0.32, 0.22), height=2.1)
        s.wall("recess%d-w" % k, a, 2.5, a, 2.85, wallc, height=2.1)
        s.wall("recess%d-e" % k, b, 2.85, b, 2.5, wallc, height=2.1)
    s.wall("west", 0, 2.5, 0, 0, wallc)
    s.wall("east", 50, 0, 50, 2.5, wallc)
    wps = [(3.0 + 2.2 * k, 1.25 + 0.08 * math.sin(1.7 * k)) for k in range(20)]
    s.path(wps, step=2.2, lights=lambda i, x, y: (1.0 - 0.1 * math.sin(i * 0.5),
                                                   (1.0, 1.0, 1.0)))
    return s


def loop():
    s = Scene("loop",
              """A rectangular loop of corridors 3 m wide around a 14 x 6 m block (20 x 12 m outer), with
a few cabinets, benches and posters along the way, different on each leg. 23 sweeps go
round it counter-clockwise and end within 0.5 m of the start pose; odometry drifts 2 %.""",
              47, 2.8)
    floor_and_ceiling(s, 0, 0, 20, 12, (0.46, 0.44, 0.40), (0.88, 0.88, 0.86))
    s.wall("outer-s", 0, 0, 20, 0, (0.68, 0.62, 0.52), NOISE % (0.5, 0.15))
    s.wall("outer-e", 20, 0, 20, 12, (0.55, 0.62, 0.70), NOISE % (0.5, 0.15))
    s.wall("outer-n", 20, 12, 0, 12, (0.66, 0.70, 0.56), NOISE % (0.5, 0.15))
    s.wall("outer-w", 0, 12, 0, 0, (0.72, 0.58, 0.50), NOISE % (0.5, 0.15))
    s.box("block", 10, 6, 14, 6, 2.8, (0.74, 0.74, 0.70))
    # Features, a few per leg.
    s.box("s-cabinet", 6.0, 0.3, 1.2, 0.6, 1.8, (0.30, 0.32, 0.38))
    s.box("s-bench", 13.5, 0.25, 1.8, 0.5, 0.45, (0.40, 0.28, 0.18))
    s.box("e-shelf", 19.7, 4.5, 0.6, 1.6, 2.0, (0.35, 0.30, 0.28))
    s.box("e-crate", 19.55, 8.0, 0.7, 0.7, 0.7, (0.20, 0.45, 0.30), yaw=0.0)
    s.box("n-cabinet", 15.0, 11.7, 0.9, 0.6, 1.4, (0.45, 0.35, 0.25))
    s.box("n-column", 8.0, 11.6, 0.5, 0.5, 2.8, (0.60, 0.60, 0.62))
    s.box("n-bin", 3.5, 11.7, 0.5, 0.5, 0.9, (0.20, 0.30, 0.60))
    s.box("w-desk", 0.45, 5.0, 0.8, 1.6, 0.75, (0.50, 0.40, 0.28))
    s.plane("s-poster", (9.0, 0.02, 1.5), (0, 1, 0), (1, 0, 0), (1.2, 0.9), (0.80, 0.30, 0.25))
    s.plane("block-panel-n", (12.0, 9.25, 1.0), (0, 0.8, 0.6), (1, 0, 0), (1.6, 1.0),
            (0.30, 0.45, 0.65))
    s.plane("block-panel-s", (5.5, 2.75, 1.2), (0.3, -0.8, 0.5), (1, 0.375, 0), (1.4, 1.0),
            (0.65, 0.55, 0.25))
    wps = [(2.0, 1.5), (17.5, 1.5), (18.5, 2.5), (18.5, 9.5), (17.5, 10.5), (2.5, 10.5),
           (1.5, 9.5), (1.5, 2.5), (2.3, 1.7)]
    lights = lambda i, x, y: (1.0 + 0.15 * math.sin(i * 0.45), (1.0 + 0.04 * math.cos(i * 0.3),
                                                                 1.0, 1.0 - 0.05 * math.cos(i * 0.3)))
    s.path(wps, lights=lights, steps=22, end_heading_deg=360.0)
    s.odometry = [("rate_hz", "10.0"), ("drift_translation", "0.02"),
                  ("drift_yaw_deg_per_m", "0.25"), ("noise_m", "0.003"), ("noise_deg", "0.1"),
                  ("seed", "4701")]
    return s


def floor_plan(name="floor", sweeps=62, purpose="", more_waypoints=()):
    s = Scene(name,
              """A floor of six 10 x 7 m rooms, three each side of a 30 m corridor 2.5 m wide (y = 7 to 9.5).
Each room has a door (1.2 m) to the corridor; rooms side by side share a door half way
along their common wall. %d sweeps: along the corridor, through the three south rooms
from door to door, up the corridor's east end into the three north rooms, back down into
the corridor and along it again to where the path began (a loop), lighting changing from
room to room. Odometry drifts 2 %%.%s""" % (sweeps, purpose), 53, 2.8)
    floor_and_ceiling(s, 0, 0, 30, 16.5, (0.47, 0.45, 0.41), (0.88, 0.88, 0.86))
    room_colours = [(0.72, 0.60, 0.48), (0.55, 0.63, 0.72), (0.68, 0.70, 0.52),
                    (0.70, 0.55, 0.60), (0.58, 0.70, 0.64), (0.74, 0.68, 0.58)]
    corridor = (0.78, 0.78, 0.74)
    door = lambda c: (c - 0.6, c + 0.6, 2.1)
    # Outer walls.
    s.wall("outer-s", 0, 0, 30, 0, room_colours[0], NOISE % (0.5, 0.12))
    s.wall("outer-n", 30, 16.5, 0, 16.5, room_colours[3], NOISE % (0.5, 0.12))
    s.wall("outer-w-s", 0, 7, 0, 0, room_colours[0])
    s.wall("outer-w-c", 0, 9.5, 0, 7, corridor)
    s.wall("outer-w-n", 0, 16.5, 0, 9.5, room_colours[3])
    s.wall("outer-e-s", 30, 0, 30, 7, room_colours[2])
    s.wall("outer-e-c", 30, 7, 30, 9.5, corridor)
    s.wall("outer-e-n", 30, 9.5, 30, 16.5, room_colours[5])
    # Corridor walls with a door to each room at its centre (x = 5, 15, 25).
    s.wall("corr-s", 0, 7, 30, 7, corridor, NOISE % (0.7, 0.08), doors=[door(c) for c in (5, 15, 25)])
    s.wall("corr-n", 30, 9.5, 0, 9.5, corridor, NOISE % (0.7, 0.08),
           doors=[door(30 - c) for c in (25, 15, 5)])
    # Walls between rooms, with a door at mid depth.
    for x in (10, 20):
        s.wall("south-x%d" % x, x, 0, x, 7, (0.70, 0.70, 0.66), doors=[door(3.5)])
        s.wall("north-x%d" % x, x, 9.5, x, 16.5, (0.70, 0.70, 0.66), doors=[door(3.5)])
    # Furniture: different in each room.
    s.box("r0-table", 5.0, 3.0, 1.6, 0.9, 0.75, (0.55, 0.35, 0.20), yaw=15.0)
    s.box("r0-cabinet", 0.4, 5.5, 0.8, 1.0, 1.8, (0.30, 0.32, 0.38))
    s.box("r1-shelf", 12.5, 0.3, 2.0, 0.6, 2.0, (0.35, 0.30, 0.28))
    s.box("r1-crate", 17.5, 5.8, 0.7, 0.7, 0.7, (0.75, 0.60, 0.30), yaw=-20.0)
    s.box("r2-desk", 27.0, 1.0, 1.6, 0.8, 0.74, (0.50, 0.40, 0.28), yaw=-10.0)
    s.box("r2-column", 23.0, 1.5, 0.5, 0.5, 2.8, (0.60, 0.60, 0.62))
    s.box("r3-sofa", 3.0, 15.9, 2.0, 0.8, 0.8, (0.25, 0.35, 0.55))
    s.box("r3-plant", 8.5, 10.4, 0.6, 0.6, 1.2, (0.20, 0.45, 0.25))
    s.box("r4-table", 15.0, 15.7, 2.2, 1.0, 0.75, (0.45, 0.30, 0.20), yaw=5.0)
    s.box("r4-cabinet", 19.5, 15.5, 0.8, 1.2, 1.6, (0.40, 0.40, 0.45))
    s.box("r5-shelf", 29.6, 13.0, 0.6, 2.0, 2.2, (0.30, 0.28, 0.26))
    s.box("r5-bin", 21.0, 10.2, 0.5, 0.5, 0.9, (0.60, 0.25, 0.20))
    s.plane("r0-panel", (6.5, 0.3, 1.0), (0, 0.8, 0.6), (1, 0, 0), (1.6, 1.2), (0.30, 0.45, 0.65))
    s.plane("r4-panel", (12.0, 16.2, 1.0), (0, -0.8, 0.6), (1, 0, 0), (1.4, 1.0), (0.65, 0.35, 0.30))
    s.plane("corr-poster", (11.0, 9.48, 1.5), (0, -1, 0), (1, 0, 0), (1.0, 0.8), (0.85, 0.75, 0.20))
    # West to east along the corridor; the north rooms east to west (a round in the
    # north-east one); the south rooms west to east (rounds in the end ones); back up into the
    # corridor and west along it over the first poses (the loop closes there).
    wps = [(2.0, 8.25), (25.0, 8.25), (25.0, 11.3), (28.0, 12.3), (27.8, 15.3), (22.8, 15.3),
           (21.8, 13.0), (17.5, 13.0), (15.0, 14.0), (12.5, 13.0), (7.5, 13.0), (5.0, 11.3),
           (5.0, 8.25), (5.0, 5.4), (2.3, 4.8), (2.3, 1.4), (7.5, 1.4), (8.7, 3.5), (12.5, 3.5),
           (15.0, 2.4), (17.5, 3.5), (22.5, 3.5), (27.6, 1.6), (27.6, 5.4), (25.0, 5.6),
           (25.0, 8.25), (9.0, 8.25)] + list(more_waypoints)
    def lights(i, x, y):
        room = (0 if x < 10 else 1 if x < 20 else 2) + (3 if y > 9.5 else 0)
        gain = [0.82, 1.05, 1.2, 0.9, 1.12, 0.78][room] if (y < 7 or y > 9.5) else 1.0
        wb = [(1.05, 1.0, 0.92), (0.95, 1.0, 1.08), (1.02, 1.0, 0.95), (1.08, 1.0, 0.9),
              (0.93, 1.0, 1.1), (1.0, 0.98, 0.95)][room] if (y < 7 or y > 9.5) else (1.0, 1.0, 1.0)
        return gain * (1.0 + 0.03 * math.sin(i)), wb
    s.path(wps, lights=lights, steps=sweeps - 1)
    s.odometry = [("rate_hz", "10.0"), ("drift_translation", "0.02"),
                  ("drift_yaw_deg_per_m", "0.25"), ("noise_m", "0.003"), ("noise_deg", "0.1"),
                  ("seed", "5301")]
    return s


def main(argv):
    check_only = "--check" in argv
    bad = False
    # The floor's walk, then on through the south-west rooms, up the corridor's middle door
    # into the north rooms and back to the corridor's west end.
    building = lambda: floor_plan("building", 100, """
The map benchmark's building (bench/map): the floor's walk, then a second round through
the west rooms (a round in the north-west one), in 100 sweeps.""", [(5.0, 8.25), (5.0, 5.4), (7.5, 3.5), (12.5, 3.5), (15.0, 5.0),
                                    (15.0, 8.25), (15.0, 11.3), (12.5, 13.0), (7.5, 13.0),
                                    (7.5, 14.6), (2.5, 14.6), (2.5, 11.4), (5.0, 11.3),
                                    (5.0, 8.25), (2.0, 8.25)])
    for make in (repeated_hall, long_corridor, loop, floor_plan, building):
        s = make()
        problems = s.check()
        if problems:
            bad = True
            print("%s: %d problem(s):" % (s.name, len(problems)))
            for p in problems[:20]:
                print("  " + p)
            continue
        text = s.toml()
        path = os.path.join(OUT, s.name + ".toml")
        if check_only:
            with open(path) as f:
                if f.read() != text:
                    print("%s: differs from the generator's output" % path)
                    bad = True
            continue
        with open(path, "w") as f:
            f.write(text)
        steps = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(s.poses, s.poses[1:])]
        turns = [abs(b[2] - a[2]) for a, b in zip(s.poses, s.poses[1:])]
        print("%s: %d poses, steps %.2f-%.2f m, turns up to %.1f deg, start-end %.2f m" % (
            path, len(s.poses), min(steps), max(steps), max(turns),
            math.hypot(s.poses[-1][0] - s.poses[0][0], s.poses[-1][1] - s.poses[0][1])))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
