#!/usr/bin/env python3
"""The report's 3D viewer in headless Chromium with software WebGL (SwiftShader).

Makes a map folder (a coloured room with intensity, a trajectory, a pose graph with a loop
closure and a rejected edge), runs `lasercam report` on it with a viewer cap below the map's
size (so that the map is thinned on a voxel grid), opens report.html from file:// and, over
the DevTools protocol (a small websocket client here, standard library only):
  - no console error, no uncaught exception, no failed load (Runtime and Log events);
  - the viewer says it drew a frame (data-viewer="ok") and says "N of M points shown, voxel";
  - a screenshot of its canvas is not blank (luminance spread, distinct colours);
  - a scripted camera move (#view=AZ,EL,DIST, as a person would link a view) changes the image,
    and so do the colour mode and the mouse (drag orbits, right-drag pans, the wheel zooms);
  - the default view comes back, the same image, through the hash and the "reset view" button;
  - without WebGL (--disable-webgl) the viewer shows the static render and says why.
Exit 0 pass, 1 fail, 77 skip (no chromium, or no libjs-three).

  test_viewer_browser.py --lasercam PATH --work DIR [--report PATH/report.html]
With --report, checks an existing report instead of making one (the pipeline's real map).
"""
import argparse
import base64
import json
import os
import random
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import time
import urllib.request
import zlib

THREE = "/usr/share/javascript/three/build/three.min.js"
CHROMIUM = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
# Software WebGL: ANGLE on SwiftShader (this Chromium's --use-gl=swiftshader gives no WebGL).
GL_FLAGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"]

failures = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


# ---- the fixture: a map folder as `lasercam map` writes it ----

def make_map(d):
    """A 10 x 6 x 2.5 m room on a 2 cm grid: floor, four walls, two boxes. Colour varies with
    position (walls in bands, a checkered floor); the far end is uncoloured (grey in RGB)."""
    os.makedirs(d, exist_ok=True)
    rnd = random.Random(7)
    pts = []
    s = 0.02

    def add(x, y, z):
        x += rnd.uniform(-0.004, 0.004)
        y += rnd.uniform(-0.004, 0.004)
        if x > 9.0:
            rgb, weight = 0, -1.0
        elif z < 0.01:
            c = 200 if (int(x / 0.5) + int(y / 0.5)) % 2 else 90
            rgb, weight = (c << 16) | (c << 8) | 60, 1.0
        else:
            band = int(z / 0.5) % 3
            r, g, b = [(220, 60, 40), (40, 160, 80), (50, 90, 210)][band]
            r = min(255, r + int(3 * x))
            rgb, weight = (r << 16) | (g << 8) | b, 1.0
        intensity = 0.5 + 2.0 * ((x * 7.0 + y * 3.0) % 1.0)
        pts.append("%.4f %.4f %.4f %d %.3f %.2f" % (x, y, z, rgb, intensity, weight))

    nx, ny, nz = int(10 / s), int(6 / s), int(2.5 / s)
    for i in range(nx):
        for j in range(ny):
            add(i * s, j * s, 0.0)
    for i in range(nx):
        for k in range(1, nz):
            add(i * s, 0.0, k * s)
            add(i * s, 6.0, k * s)
    for j in range(ny):
        for k in range(1, nz):
            add(0.0, j * s, k * s)
            add(10.0, j * s, k * s)
    for (bx, by) in [(3.0, 2.0), (6.5, 4.0)]:  # two 1 m boxes
        for i in range(50):
            for k in range(50):
                add(bx + i * s, by, k * s)
                add(bx, by + i * s, k * s)
    with open(os.path.join(d, "map.pcd"), "w") as f:
        f.write("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb intensity weight\nSIZE 4 4 4 4 4 4\n"
                "TYPE F F F U F F\nCOUNT 1 1 1 1 1 1\nWIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
                "POINTS %d\nDATA ascii\n" % (len(pts), len(pts)))
        f.write("\n".join(pts) + "\n")
    # A loop around the room at 1 m height: 12 poses.
    poses = [(1.5 + 7.0 * t, 1.2, 1.0) for t in (0, 0.25, 0.5, 0.75, 1.0)] + \
            [(8.5, 3.0, 1.0)] + \
            [(8.5 - 7.0 * t, 4.8, 1.0) for t in (0, 0.25, 0.5, 0.75, 1.0)] + [(1.5, 3.0, 1.0)]
    with open(os.path.join(d, "trajectory.tum"), "w") as f:
        for i, (x, y, z) in enumerate(poses):
            f.write("%.3f %.4f %.4f %.4f 0 0 0 1\n" % (100.0 + i, x, y, z))
    with open(os.path.join(d, "graph.tsv"), "w") as f:
        f.write("# lasercam map graph\n")
        for i, (x, y, z) in enumerate(poses):
            f.write("pose\t%d\t%d\t%.4f\t%.4f\t%.4f\t1\t%d\n" % (i, i, x, y, z, 1 if i == 6 else 0))
        for i in range(len(poses) - 1):
            f.write("edge\tsequential\tok\t1\t0\t%d\t%d\n" % (i, i + 1))
        f.write("edge\tloop\tok\t1\t0\t%d\t0\n" % (len(poses) - 1))
        f.write("edge\tloop\tflagged\t0\t1\t2\t9\n")
    return len(pts)


# ---- a DevTools protocol client over a websocket (RFC 6455, client side) ----

class DevTools:
    def __init__(self, ws_url):
        m = re.match(r"ws://([^:/]+):(\d+)(/.*)", ws_url)
        self.sock = socket.create_connection((m.group(1), int(m.group(2))), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(("GET %s HTTP/1.1\r\nHost: %s:%s\r\nUpgrade: websocket\r\n"
                           "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n" % (m.group(3), m.group(1), m.group(2), key)).encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise RuntimeError("devtools: connection closed during the handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise RuntimeError("devtools: handshake refused: %r" % head.split(b"\r\n")[0])
        self.buf = head.split(b"\r\n\r\n", 1)[1]
        self.next_id = 0
        self.events = []

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise RuntimeError("devtools: connection closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def _send_frame(self, opcode, payload):
        head = bytes([0x80 | opcode])
        n = len(payload)
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        body = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(head + mask + body)

    def _message(self):
        data = b""
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            payload = self._read(n)
            opcode = b0 & 0x0F
            if opcode == 9:  # ping
                self._send_frame(10, payload)
                continue
            if opcode == 8:
                raise RuntimeError("devtools: closed by the browser")
            data += payload
            if b0 & 0x80:
                return json.loads(data.decode())

    def call(self, method, **params):
        self.next_id += 1
        my = self.next_id
        self._send_frame(1, json.dumps({"id": my, "method": method, "params": params}).encode())
        while True:
            msg = self._message()
            if msg.get("id") == my:
                if "error" in msg:
                    raise RuntimeError("%s: %s" % (method, msg["error"]))
                return msg.get("result", {})
            if "method" in msg:
                self.events.append(msg)

    def wait_event(self, method, timeout_s):
        end = time.time() + timeout_s
        for e in self.events:
            if e["method"] == method:
                return e
        while time.time() < end:
            msg = self._message()
            if "method" in msg:
                self.events.append(msg)
                if msg["method"] == method:
                    return msg
        raise RuntimeError("no %s within %d s" % (method, timeout_s))

    def js(self, expr):
        r = self.call("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError("page script failed: %s: %s" % (expr, r["exceptionDetails"]))
        return r["result"].get("value")


def console_errors(events):
    """Console errors, uncaught exceptions and failed loads, as lines."""
    out = []
    for e in events:
        p = e.get("params", {})
        if e["method"] == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console.%s: %s" % (p["type"], " ".join(str(a.get("value", a.get("description")))
                                                             for a in p.get("args", []))))
        elif e["method"] == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            out.append("exception: %s %s" % (d.get("text"), d.get("exception", {}).get("description", "")))
        elif e["method"] == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            out.append("log: %s (%s)" % (p["entry"].get("text"), p["entry"].get("url", "")))
    return out


class Browser:
    def __init__(self, exe, profile, extra):
        shutil.rmtree(profile, ignore_errors=True)
        os.makedirs(profile)
        self.proc = subprocess.Popen(
            [exe, "--headless=new", "--no-sandbox", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--hide-scrollbars",
             "--window-size=1200,1000", "--remote-debugging-port=0", "--user-data-dir=" + profile]
            + extra + ["about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        port_file = os.path.join(profile, "DevToolsActivePort")
        end = time.time() + 30
        while not os.path.exists(port_file) or len(open(port_file).read().split()) < 2:
            if time.time() > end or self.proc.poll() is not None:
                self.close()
                raise RuntimeError("chromium did not open its DevTools port")
            time.sleep(0.1)
        port = open(port_file).read().split()[0]
        pages = json.load(urllib.request.urlopen("http://127.0.0.1:%s/json/list" % port, timeout=10))
        page = [p for p in pages if p.get("type") == "page"][0]
        self.dt = DevTools(page["webSocketDebuggerUrl"])
        for domain in ("Runtime", "Log", "Page"):
            self.dt.call(domain + ".enable")

    def open(self, url, timeout_s=40):
        self.dt.events = [e for e in self.dt.events if e["method"] != "Page.loadEventFired"]
        self.dt.call("Page.navigate", url=url)
        self.dt.wait_event("Page.loadEventFired", timeout_s)
        end = time.time() + timeout_s
        while time.time() < end:
            state = self.dt.js("(document.getElementById('viewer')||{getAttribute:()=>'absent'})"
                               ".getAttribute('data-viewer')")
            if state != "loading":
                return state
            time.sleep(0.2)
        return "loading"

    def frame(self):
        """Waits for two animation frames: what the last render drew is on screen."""
        self.dt.js("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")

    def shot(self, selector, save_as):
        """The element's pixels: (width, height, rows of RGB bytes); the PNG kept as save_as."""
        # The element at the top of the viewport, the page scrolled by whole pixels: every
        # shot of the same view samples the same pixels.
        r = self.dt.js("(() => { const e = document.querySelector(%s); "
                       "scrollTo(0, Math.floor(e.getBoundingClientRect().top + scrollY)); "
                       "const b = e.getBoundingClientRect(); return [b.left + scrollX, b.top + scrollY, "
                       "b.width, b.height]; })()" % json.dumps(selector))
        self.frame()
        png = base64.b64decode(self.dt.call(
            "Page.captureScreenshot", format="png", captureBeyondViewport=True,
            clip={"x": r[0], "y": r[1], "width": r[2], "height": r[3], "scale": 0.5})["data"])
        with open(save_as, "wb") as f:
            f.write(png)
        return decode_png(png)

    def _canvas_centre(self):
        return self.dt.js("(() => { const e = document.querySelector('#viewer-canvas canvas'); "
                          "scrollTo(0, Math.floor(e.getBoundingClientRect().top + scrollY)); "
                          "const b = e.getBoundingClientRect(); "
                          "return [b.left + b.width / 2, b.top + b.height / 2]; })()")

    def drag(self, button, dx, dy):
        """A mouse drag from the canvas's centre, in 10 steps."""
        x, y = self._canvas_centre()
        mask = {"left": 1, "right": 2}[button]
        ev = lambda kind, px, py, buttons: self.dt.call(
            "Input.dispatchMouseEvent", type=kind, x=px, y=py, button=button, buttons=buttons, clickCount=1)
        ev("mousePressed", x, y, mask)
        for k in range(1, 11):
            ev("mouseMoved", x + dx * k / 10, y + dy * k / 10, mask)
        ev("mouseReleased", x + dx, y + dy, 0)

    def wheel(self, delta_y):
        x, y = self._canvas_centre()
        self.dt.call("Input.dispatchMouseEvent", type="mouseWheel", x=x, y=y, deltaX=0, deltaY=delta_y)

    def close(self):
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()


# ---- PNG (8-bit RGB or RGBA, as Chromium writes screenshots) ----

def decode_png(data):
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    assert depth == 8 and ctype in (2, 6), "PNG depth %d colour type %d" % (depth, ctype)
    bpp = 3 if ctype == 2 else 4
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if f == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif f == 2:
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 255
        elif f == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif f == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else (b if pb <= pc else c))) & 255
        rows.append(bytes(line[j] for i in range(0, stride, bpp) for j in (i, i + 1, i + 2)))
        prev = line
    return w, h, rows


def stats(img):
    """(luminance standard deviation, distinct colours at 4 bits a channel, share of non-white)."""
    w, h, rows = img
    lum, colours, ink = [], set(), 0
    for row in rows:
        for i in range(0, len(row), 3):
            r, g, b = row[i], row[i + 1], row[i + 2]
            lum.append(0.299 * r + 0.587 * g + 0.114 * b)
            colours.add((r >> 4, g >> 4, b >> 4))
            ink += 1 if min(r, g, b) < 235 else 0
    mean = sum(lum) / len(lum)
    sd = (sum((v - mean) ** 2 for v in lum) / len(lum)) ** 0.5
    return sd, len(colours), ink / len(lum)


def difference(a, b, margin=2, of_drawn=False):
    """Share of pixels whose colour differs by more than 24 in some channel, leaving out a
    margin (the screenshot's resampling at the clip's edges varies from shot to shot); of the
    pixels drawn (not white) in either image when of_drawn."""
    if a[0] != b[0] or a[1] != b[1]:
        return 1.0
    changed = total = 0
    for ra, rb in zip(a[2][margin:-margin], b[2][margin:-margin]):
        for i in range(3 * margin, len(ra) - 3 * margin, 3):
            if of_drawn and min(ra[i:i + 3]) >= 235 and min(rb[i:i + 3]) >= 235:
                continue
            total += 1
            if max(abs(ra[i] - rb[i]), abs(ra[i + 1] - rb[i + 1]), abs(ra[i + 2] - rb[i + 2])) > 24:
                changed += 1
    return changed / max(total, 1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lasercam")
    ap.add_argument("--work", required=True)
    ap.add_argument("--report", help="check this report.html instead of making one")
    args = ap.parse_args()
    exe = next((p for p in CHROMIUM if os.path.exists(p)), None)
    if exe is None:
        print("SKIP: chromium is not installed (scripts/setup installs it)")
        return 77
    if not os.path.exists(THREE):
        print("SKIP: %s is missing (scripts/setup installs libjs-three)" % THREE)
        return 77
    shutil.rmtree(args.work, ignore_errors=True)
    os.makedirs(args.work)

    cap = None
    if args.report:
        report = os.path.abspath(args.report)
        if not os.path.exists(report):
            print("SKIP: no %s (its fixture did not run)" % report)
            return 77
    else:
        t0 = time.time()
        total = make_map(os.path.join(args.work, "map"))
        cap = 60000
        out = os.path.join(args.work, "report")
        r = subprocess.run([args.lasercam, "report", "--out", out, "--map", os.path.join(args.work, "map"),
                            "--viewer-max-points", str(cap), "--width", "480", "--height", "360"],
                           capture_output=True, text=True)
        print(r.stdout + r.stderr)
        check(r.returncode == 0, "lasercam report exits 0 (got %d)" % r.returncode)
        report = os.path.join(out, "report.html")
        for f in ("three.min.js", "OrbitControls.js", "viewer.js", "viewer_data.js"):
            check(os.path.exists(os.path.join(out, "viewer", f)), "viewer/%s beside report.html" % f)
        print("fixture: %d points, report in %.1f s" % (total, time.time() - t0))

    url = "file://" + report
    b = Browser(exe, os.path.join(args.work, "profile-gl"), GL_FLAGS)
    try:
        state = b.open(url)
        check(state == "ok", "viewer drew a frame (data-viewer=%r, why=%r)" %
              (state, b.dt.js("document.getElementById('viewer').getAttribute('data-why')")))
        info = b.dt.js("document.getElementById('viewer-info').textContent")
        print("viewer says: " + info)
        m = re.match(r"(\d+) of (\d+) points shown(, voxel ([\d.]+) cm)?", info)
        check(m is not None, "viewer says how many points it shows")
        if m and cap is not None:
            shown, of = int(m.group(1)), int(m.group(2))
            check(of == total, "of the map's %d points (says %d)" % (total, of))
            check(0.5 * cap < shown <= cap, "shows at most the cap %d and more than half of it (%d)" % (cap, shown))
            check(m.group(4) is not None, "says the voxel it thinned on")
        default = b.shot("#viewer-canvas canvas", os.path.join(args.work, "viewer-default.png"))
        sd, ncol, ink = stats(default)
        print("default view: %dx%d, luminance sd %.1f, %d colours, %.0f %% non-white" %
              (default[0], default[1], sd, ncol, 100 * ink))
        check(sd > 15, "canvas not blank: luminance spread > 15 (%.1f)" % sd)
        check(ncol > 40, "canvas not blank: > 40 distinct colours (%d)" % ncol)
        # A long map seen across its diagonal leaves much of the canvas white (the corridor loop
        # of the pipeline: 9 %); a blank canvas is 0 %.
        check(ink > 0.05, "canvas not blank: > 5 %% of it drawn (%.0f %%)" % (100 * ink))
        # A scripted camera move, as a link would give it.
        b.dt.js("location.hash = '#view=60,70,9'")
        moved = b.shot("#viewer-canvas canvas", os.path.join(args.work, "viewer-moved.png"))
        d = difference(default, moved)
        print("after #view=60,70,9: %.0f %% of pixels changed" % (100 * d))
        check(d > 0.10, "the camera move changes > 10 %% of the canvas (%.0f %%)" % (100 * d))
        b.dt.js("location.hash = '#view=60,70,9&colour=height'")
        height = b.shot("#viewer-canvas canvas", os.path.join(args.work, "viewer-height.png"))
        d = difference(moved, height)
        print("colour by height: %.0f %% of pixels changed" % (100 * d))
        check(d > 0.05, "colour by height changes the image (%.0f %%)" % (100 * d))
        # The mouse, as a person uses it: drag orbits, right-drag pans, the wheel zooms.
        last = height
        for what, gesture in (("left-drag (orbit)", lambda: b.drag("left", 160, 40)),
                              ("right-drag (pan)", lambda: b.drag("right", 120, -60)),
                              ("wheel (zoom)", lambda: b.wheel(-400))):
            gesture()
            now = b.shot("#viewer-canvas canvas", os.path.join(args.work, "viewer-mouse.png"))
            d = difference(last, now)
            print("%s: %.0f %% of pixels changed" % (what, 100 * d))
            check(d > 0.10, "%s changes > 10 %% of the canvas (%.0f %%)" % (what, 100 * d))
            last = now
        # Back to the default view: through the hash (no view in it), and through the button
        # after another drag; both give the first image again.
        b.dt.js("location.hash = '#colour=rgb'")
        again = b.shot("#viewer-canvas canvas", os.path.join(args.work, "viewer-again.png"))
        d = difference(default, again)
        check(d < 0.002, "a hash without a view gives the default view back (%.1f %% differ)" % (100 * d))
        b.dt.js("location.hash = '#colour=rgb&size=6'")
        big = b.shot("#viewer-canvas canvas", os.path.join(args.work, "viewer-size.png"))
        d = difference(again, big, of_drawn=True)
        print("point size 6: %.0f %% of the drawn pixels changed" % (100 * d))
        check(d > 0.20, "a larger point size changes > 20 %% of the drawn pixels (%.0f %%)" % (100 * d))
        b.dt.js("location.hash = '#colour=rgb&size=2'")
        b.drag("left", -200, 30)
        b.dt.js("document.getElementById('viewer-reset').click()")
        reset = b.shot("#viewer-canvas canvas", os.path.join(args.work, "viewer-reset.png"))
        d = difference(default, reset)
        check(d < 0.002, "'reset view' after a drag gives the default view back (%.1f %% differ)" % (100 * d))
        errs = console_errors(b.dt.events)
        for e in errs:
            print("  " + e)
        check(not errs, "no console error, exception or failed load (%d)" % len(errs))
    finally:
        b.close()

    # Without WebGL: the static render, and why.
    b = Browser(exe, os.path.join(args.work, "profile-nogl"), ["--disable-webgl", "--disable-3d-apis"])
    try:
        state = b.open(url)
        why = b.dt.js("document.getElementById('viewer').getAttribute('data-why')") or ""
        print("without WebGL: data-viewer=%r, why=%r" % (state, why))
        check(state == "fallback" and "WebGL" in why, "without WebGL the viewer falls back and says why")
        img = b.dt.js("(() => { const i = document.querySelector('#viewer-fallback img'); "
                      "return i && i.complete && i.naturalWidth > 0 && i.offsetWidth > 0; })()")
        check(bool(img), "without WebGL the static render is shown in its place")
    finally:
        b.close()

    print("FAILED: " + "; ".join(failures) if failures else "every check passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
