#!/usr/bin/env python3
"""Per-channel counts and rates of an lcm-logger file, every message decoded with the
lasercam types that lcm-gen --python generates (lcmtypes/; docs/robot-guide.md, "LCM's own
tools"). An example of scripting over logs: summarise() is the loop to start from.

    .venv/bin/python scripts/lcm_log_summary.py LOG [--json] [--types DIR]

Each event's type is found by its fingerprint (its first 8 bytes), as lcm-spy does, so a
lasercam message on any channel is decoded; channels of other types are counted and shown
as "-". DIR is the folder holding the generated package `lasercam` (default: the
LASERCAM_LCMTYPES_PYTHON variable, else the first of build/release/lcmtypes/python of this
checkout, /usr/local/share/lasercam/python and /usr/share/lasercam/python that has it). Needs
the Python module `lcm` (lcm.EventLog): scripts/setup installs it in .venv.

Exit status: 0 every lasercam message decoded; 1 some did not (each channel's count of
them is shown), or the log is damaged or cut short (lcm.EventLog stops at the first bad
event header: the counts are those before it); 2 a bad command line, no log, or the `lcm` module or the types
are missing.
"""
import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TYPE_DIRS = [
    os.path.join(HERE, "..", "build", "release", "lcmtypes", "python"),  # this checkout's build
    "/usr/local/share/lasercam/python",  # cmake --install --component lcmtypes
    "/usr/share/lasercam/python",
]


def load_types(types_dir=None):
    """The generated lasercam types: {packed fingerprint: class}. Imports the package from
    types_dir (or the default folders); raises ImportError saying where it looked."""
    candidates = [types_dir] if types_dir else (
        [os.environ["LASERCAM_LCMTYPES_PYTHON"]] if os.environ.get("LASERCAM_LCMTYPES_PYTHON")
        else TYPE_DIRS)
    for d in candidates:
        if os.path.isfile(os.path.join(d, "lasercam", "__init__.py")):
            sys.path.insert(0, os.path.abspath(d))
            break
    else:
        raise ImportError("no generated lasercam package in " + ", ".join(candidates) +
                          " (build the target lasercam_lcmtypes_python, or pass --types DIR)")
    import lasercam  # noqa: E402 (the generated package)
    types = {}
    for name in dir(lasercam):
        cls = getattr(lasercam, name)
        if isinstance(cls, type) and hasattr(cls, "_get_packed_fingerprint"):
            types[cls._get_packed_fingerprint()] = cls
    if not types:
        raise ImportError("the package lasercam in %s holds no LCM type" % os.path.dirname(lasercam.__file__))
    return types


def summarise(log_path, types, on_message=None):
    """Reads every event of the log. Returns {channel: {"count", "bytes", "type",
    "undecodable", "first_utime", "last_utime"}} (utimes: the logger's event timestamps), the
    number of events, and the byte offset where reading stopped, None when it reached the end
    (lcm.EventLog stops at the first damaged event header, or at a last event cut short;
    `lasercam inspect` reads past damage).
    on_message(event, message), when given, is called with each decoded lasercam message; a
    message that does not decode is counted in "undecodable" instead."""
    import lcm  # noqa: E402 (the PyPI package `lcm`; .venv from scripts/setup)
    channels = {}
    events = 0
    consumed = 0  # bytes of the events read: a 28-byte header, the channel name, the data
    log = lcm.EventLog(log_path, "r")
    try:
        for ev in log:
            events += 1
            consumed += 28 + len(ev.channel.encode()) + len(ev.data)
            c = channels.get(ev.channel)
            if c is None:
                c = channels[ev.channel] = {"count": 0, "bytes": 0, "type": None, "undecodable": 0,
                                            "first_utime": ev.timestamp, "last_utime": ev.timestamp}
            c["count"] += 1
            c["bytes"] += len(ev.data)
            c["first_utime"] = min(c["first_utime"], ev.timestamp)
            c["last_utime"] = max(c["last_utime"], ev.timestamp)
            cls = types.get(bytes(ev.data[:8]))
            if cls is None:
                continue
            if c["type"] is None:
                c["type"] = cls.__name__
            elif cls.__name__ not in c["type"].split(","):  # a channel carrying several types
                c["type"] += "," + cls.__name__
            try:
                msg = cls.decode(ev.data)
            except Exception:  # struct.error, ValueError, UnicodeDecodeError: a damaged message
                c["undecodable"] += 1
                continue
            if on_message is not None:
                on_message(ev, msg)
        # Bytes left over: a damaged event header, or a last event cut short.
        stopped_at = consumed if consumed < log.size() else None
    finally:
        log.close()
    return channels, events, stopped_at


def rate_hz(c):
    """Messages per second over the channel's time span, as `lasercam inspect` counts it."""
    span = 1e-6 * (c["last_utime"] - c["first_utime"])
    return (c["count"] - 1) / span if c["count"] > 1 and span > 0 else 0.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", help="an lcm-logger file")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--types", metavar="DIR", help="folder holding the generated package lasercam")
    a = ap.parse_args(argv)
    if not os.path.isfile(a.log):
        print("lcm_log_summary: no log %s" % a.log, file=sys.stderr)
        return 2
    try:
        import lcm  # noqa: F401
    except ImportError:
        print("lcm_log_summary: no Python module lcm: run scripts/setup and use .venv/bin/python",
              file=sys.stderr)
        return 2
    try:
        types = load_types(a.types)
    except ImportError as e:
        print("lcm_log_summary: %s" % e, file=sys.stderr)
        return 2
    try:
        channels, events, stopped_at = summarise(a.log, types)
    except IOError as e:
        print("lcm_log_summary: %s: %s" % (a.log, e), file=sys.stderr)
        return 2
    t0 = min((c["first_utime"] for c in channels.values()), default=0)
    undecodable = sum(c["undecodable"] for c in channels.values())
    if a.json:
        out = {"log": a.log, "events": events, "undecodable": undecodable,
               "stopped_at_byte": stopped_at, "channels": {
            name: {"type": c["type"], "count": c["count"], "bytes": c["bytes"],
                   "undecodable": c["undecodable"], "rate_hz": round(rate_hz(c), 6),
                   "first_s": round(1e-6 * (c["first_utime"] - t0), 6),
                   "last_s": round(1e-6 * (c["last_utime"] - t0), 6)}
            for name, c in sorted(channels.items())}}
        print(json.dumps(out, indent=2))
    else:
        print("%s: %d events" % (a.log, events))
        print("%-18s %-14s %8s %10s %9s %9s %9s %s" % ("channel", "type", "count", "bytes", "rate_hz",
                                                   "first_s", "last_s", "undecodable"))
        for name, c in sorted(channels.items()):
            print("%-18s %-14s %8d %10d %9.3f %9.3f %9.3f %d" % (
                name, c["type"] or "-", c["count"], c["bytes"], rate_hz(c),
                1e-6 * (c["first_utime"] - t0), 1e-6 * (c["last_utime"] - t0), c["undecodable"]))
    if stopped_at is not None:
        print("lcm_log_summary: damaged log: reading stopped at byte %d of %d (`lasercam inspect` "
              "reads past damage)" % (stopped_at, os.path.getsize(a.log)), file=sys.stderr)
    return 1 if undecodable or stopped_at is not None else 0


if __name__ == "__main__":
    sys.exit(main())
