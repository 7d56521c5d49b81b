"""The Python modules that lcm-gen --python makes of lcmtypes/, on a recorded log: every event
read with lcm.EventLog and decoded with its channel's type (a decode failure, bytes that do
not encode back the same, or an event on a channel without a lasercam type fails), the
counts per channel against `lasercam inspect LOG --json`, and scripts/lcm_log_summary.py's
counts and rates against the same.

    .venv/bin/python tests/lcmtypes/test_lcmtypes_python.py --log LOG --lasercam EXE \
        --types DIR --summary scripts/lcm_log_summary.py [--require CH,CH] [--skip-file F]

Exit status: 0 passed, 1 failed (each failure printed), 77 skipped (--skip-file exists: the
log's fixture skipped, the file says why).
"""
import argparse
import json
import os
import subprocess
import sys

# The lasercam channels (common/include/lasercam/channels.hpp, docs/ARCHITECTURE.md).
CHANNEL_TYPES = {
    "LASER_SCAN": "laser_scan_t",
    "TILT_STATE": "tilt_state_t",
    "CAMERA_IMAGE": "image_t",
    "SWEEP": "sweep_t",
    "LASERCAMD_STATUS": "status_t",
    "LASERCAM_RIG": "rig_t",
    "ODOMETRY": "odometry_t",
}

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        if len(failures) <= 20:
            print("FAIL: " + what)
    return ok


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--log", required=True)
    ap.add_argument("--lasercam", required=True, help="the lasercam executable")
    ap.add_argument("--types", required=True, help="folder holding the generated package lasercam")
    ap.add_argument("--summary", required=True, help="scripts/lcm_log_summary.py")
    ap.add_argument("--require", default="", help="comma-separated channels that must be in the log")
    ap.add_argument("--skip-file", default="-",
                    help="when this file exists, skip with its content as the reason (-: none)")
    a = ap.parse_args()
    if a.skip_file != "-" and os.path.exists(a.skip_file):
        with open(a.skip_file) as f:
            print("SKIPPED: the log's fixture skipped: " + f.read().strip())
        return 77

    try:
        import lcm
    except ImportError as e:
        print("FAIL: no Python module lcm (%s): run scripts/setup, which makes .venv with it" % e)
        return 1
    sys.path.insert(0, a.types)
    try:
        import lasercam
    except ImportError as e:
        print("FAIL: no generated package lasercam in %s (%s)" % (a.types, e))
        return 1
    try:
        from importlib.metadata import version
        lcm_version = version("lcm")
    except Exception:
        lcm_version = "?"
    print("lcm %s from %s; lasercam types from %s" % (
        lcm_version, os.path.dirname(lcm.__file__), os.path.dirname(lasercam.__file__)))
    classes = {}
    for ch, name in CHANNEL_TYPES.items():
        if check(hasattr(lasercam, name), "the generated package has no %s (channel %s)" % (name, ch)):
            classes[ch] = getattr(lasercam, name)
    if failures:
        return 1

    # Exit status 4: damaged, summarised all the same (and failed below).
    inspect = subprocess.run([a.lasercam, "inspect", a.log, "--json"], capture_output=True, text=True)
    if not check(inspect.returncode in (0, 4), "lasercam inspect exited %d: %s" % (inspect.returncode, inspect.stderr)):
        return 1
    want = json.loads(inspect.stdout)
    check(not want["damaged"], "lasercam inspect says the log is damaged")

    counts = {}
    events = 0
    log = lcm.EventLog(a.log, "r")
    for ev in log:
        events += 1
        cls = classes.get(ev.channel)
        if not check(cls is not None, "event %d on channel %s, which has no lasercam type" % (ev.eventnum, ev.channel)):
            continue
        counts[ev.channel] = counts.get(ev.channel, 0) + 1
        try:
            msg = cls.decode(ev.data)
        except Exception as e:  # the fingerprint differs (ValueError), too few bytes (struct.error)
            check(False, "%s event %d does not decode as %s: %r" % (ev.channel, ev.eventnum, cls.__name__, e))
            continue
        check(msg.encode() == ev.data, "%s event %d: %s encodes back to other bytes" % (
            ev.channel, ev.eventnum, cls.__name__))
    log.close()

    print("%-18s %-14s %8s %8s" % ("channel", "type", "python", "inspect"))
    for ch in sorted(set(counts) | set(want["channels"])):
        n = counts.get(ch, 0)
        w = want["channels"].get(ch, {}).get("count", 0)
        print("%-18s %-14s %8d %8d" % (ch, CHANNEL_TYPES.get(ch, "-"), n, w))
        check(n == w, "%s: decoded %d messages, lasercam inspect counted %d" % (ch, n, w))
        check(want["channels"].get(ch, {}).get("undecodable", 0) == 0,
              "%s: lasercam inspect could not decode some" % ch)
    check(events == want["events"], "read %d events, lasercam inspect counted %d" % (events, want["events"]))
    for ch in filter(None, a.require.split(",")):
        check(counts.get(ch, 0) > 0, "required channel %s is not in the log" % ch)

    # The example script on the same log: the same counts, and rates as inspect gives them.
    summary = subprocess.run([sys.executable, a.summary, a.log, "--json", "--types", a.types],
                             capture_output=True, text=True)
    if check(summary.returncode == 0, "lcm_log_summary.py exited %d: %s" % (summary.returncode, summary.stderr)):
        got = json.loads(summary.stdout)
        check(got["events"] == want["events"], "lcm_log_summary.py: %d events, inspect %d" % (
            got["events"], want["events"]))
        check(got["stopped_at_byte"] is None, "lcm_log_summary.py stopped at byte %s" % got["stopped_at_byte"])
        check(set(got["channels"]) == set(want["channels"]), "lcm_log_summary.py channels %s, inspect %s" % (
            sorted(got["channels"]), sorted(want["channels"])))
        for ch, c in got["channels"].items():
            w = want["channels"].get(ch)
            if w is None:
                continue
            check(c["count"] == w["count"], "lcm_log_summary.py %s: %d messages, inspect %d" % (ch, c["count"], w["count"]))
            check(c["type"] == CHANNEL_TYPES.get(ch), "lcm_log_summary.py %s: type %s" % (ch, c["type"]))
            check(c["undecodable"] == 0, "lcm_log_summary.py %s: %d undecodable" % (ch, c["undecodable"]))
            check(abs(c["rate_hz"] - w["rate_hz"]) <= 1e-5 * max(1.0, w["rate_hz"]),
                  "lcm_log_summary.py %s: %.6f Hz, inspect %.6f Hz" % (ch, c["rate_hz"], w["rate_hz"]))

    print("%d events, %d channels: %s" % (events, len(counts), "passed" if not failures else "%d failures" % len(failures)))
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
