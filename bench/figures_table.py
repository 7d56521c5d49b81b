#!/usr/bin/env python3
"""bench/figures' second half: parses the raw output of each group's runs and writes the table.

    figures_table.py --src SRC --work WORK --out FILE --build BUILD --runs N --groups a,b

WORK/GROUP/meta holds what bench/figures recorded (started=, load_before=, command=, one
run= line per run: index, exit status, wall seconds, load average after it; load_after=,
or not_run=REASON); WORK/GROUP/runI.out the run's stdout. The table goes into FILE between
BEGIN and END (below), one section per group; a group not in --groups keeps the section of
its last run. Standard library only.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import os
import platform
import re
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path

BEGIN = "<!-- bench/figures: begin -->"
END = "<!-- bench/figures: end -->"
GROUPS = ["demo", "fusion", "registration", "sweeps", "daemon", "map"]
TITLES = {
    "demo": "The demo's real chain (scripts/demo's recordings and scripts/process)",
    "fusion": "Colour fusion (`bench/fusion`)",
    "registration": "Registration (`bench/registration`)",
    "sweeps": "Sweep assembly (`bench/sweeps`)",
    "daemon": "The daemon streaming (`bench/daemon/run_bench.sh`)",
    "map": "A building-sized map (`bench/map/run_map_bench.sh`)",
}
NUM = r"(-?\d+(?:\.\d+)?)"


@dataclass
class Figure:
    name: str
    unit: str
    claim: str
    values: list = field(default_factory=list)  # (number, decimals) per run that gave it


@dataclass
class Group:
    name: str
    meta: dict
    runs: list          # (index, status, wall_s, load_after)
    figures: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    extra: str = ""     # Markdown shown under the rows (registration's summary table)

    def add(self, name: str, unit: str, claim: str, text: str | None, scale: float = 1.0,
            absolute: bool = False):
        """One run's value of a figure, kept with the decimals it was printed with."""
        f = self.figures.setdefault(name, Figure(name, unit, claim))
        if text is None:
            return
        v = float(text) * scale
        f.values.append((abs(v) if absolute else v, len(text.split(".")[1]) if "." in text else 0))


def read_meta(path: Path) -> tuple[dict, list]:
    meta, runs = {}, []
    for line in path.read_text().splitlines():
        key, _, value = line.partition("=")
        if key == "run":
            w = value.split()
            runs.append((int(w[0]), int(w[1]), float(w[2]), " ".join(w[3:6])))
        else:
            meta[key] = value
    return meta, runs


def search(pattern: str, text: str):
    m = re.search(pattern, text)
    return m.groups() if m else None


# ---- the groups' parsers: each adds one value per figure per run ----------------------------

README_DEMO = "README, demo paragraph"
RIG_DOC = "summary.txt only (not quoted in the docs)"


def parse_demo(g: Group, work: Path):
    for i, status, _, _ in g.runs:
        run = work / f"run{i}"
        summary = run / "summary.txt"
        if not summary.is_file():
            g.notes.append(f"run {i}: exit {status}, no summary.txt (output: {work}/run{i}.out)")
            continue
        s = summary.read_text()
        times = dict(l.split("=", 1) for l in (run / "times").read_text().split()) \
            if (run / "times").is_file() else {}
        if status == 0:
            g.add("demo: recording and processing, wall", "s", "README, demo paragraph",
                  times.get("total_s"))
        g.add("demo: the two recordings, wall", "s", README_DEMO, times.get("recording_s"))
        r = search(r"about the axis " + NUM + " -> " + NUM + " deg, across " + NUM + " -> " + NUM +
                   " deg, backlash " + NUM + " -> " + NUM + " deg, translation " + NUM + " -> " + NUM,
                   s) or [None] * 8
        g.add("rig: about the tilt axis vs truth, nominal rig", "deg", RIG_DOC, r[0], absolute=True)
        g.add("rig: about the tilt axis vs truth, calibrated", "deg", README_DEMO, r[1], absolute=True)
        g.add("rig: across the axis (about the laser's z) vs truth, calibrated", "deg", README_DEMO,
              r[3], absolute=True)
        g.add("rig: backlash vs truth, calibrated", "deg", README_DEMO, r[5], absolute=True)
        g.add("rig: mount translation vs truth, calibrated", "mm", README_DEMO, r[7])
        r = search(r"planes' RMS " + NUM + " -> " + NUM + " mm", s) or [None] * 2
        g.add("rig: planes' RMS, nominal rig", "mm", RIG_DOC, r[0])
        g.add("rig: planes' RMS, calibrated", "mm", RIG_DOC, r[1])
        r = search(r"calibration error: +" + NUM + " cm, " + NUM + r" deg, the camera against the laser"
                   r" \(on the arm " + NUM + " cm, " + NUM + " deg", s) or [None] * 4
        g.add("camera vs laser, calibrated rig: translation", "cm", README_DEMO, r[0])
        g.add("camera vs laser, calibrated rig: rotation", "deg", README_DEMO, r[1])
        g.add("camera on the arm, calibrated rig: translation", "cm", RIG_DOC, r[2])
        g.add("camera on the arm, calibrated rig: rotation", "deg", RIG_DOC, r[3])
        r = search(r"calibration error:.*held-out " + NUM + " px", s)
        g.add("held-out reprojection, calibrated rig", "px", README_DEMO, r and r[0])
        r = search(r"trajectory error: +ATE " + NUM + r" cm \(aligned " + NUM + r" cm\), worst pair " + NUM +
                   " cm / " + NUM, s) or [None] * 4
        g.add("corridor ATE, calibrated rig", "cm", README_DEMO, r[0])
        g.add("corridor ATE after rigid alignment, calibrated rig", "cm", RIG_DOC, r[1])
        g.add("corridor worst pair, calibrated rig", "cm", RIG_DOC, r[2])
        nominal = search(r"with the nominal rig: +(.*)", s)
        n = nominal[0] if nominal else ""
        r = search(r"calibration " + NUM + " cm, " + NUM + " deg", n) or [None] * 2
        g.add("camera vs laser, nominal rig: translation", "cm", RIG_DOC, r[0])
        g.add("camera vs laser, nominal rig: rotation", "deg", README_DEMO, r[1])
        r = search(r"held-out " + NUM + " px", n)
        g.add("held-out reprojection, nominal rig", "px", README_DEMO, r and r[0])
        r = search(r"ATE " + NUM + r" cm \(aligned " + NUM + r" cm\)", n) or [None] * 2
        g.add("corridor ATE, nominal rig", "cm", README_DEMO, r[0])
        g.add("corridor ATE after rigid alignment, nominal rig", "cm", RIG_DOC, r[1])
        r = search(r"points in the map: +(\d+) \((\d+) coloured", s) or [None] * 2
        g.add("points in the map", "points", RIG_DOC, r[0])
        r = search(r"pose graph: +(\d+) poses, (\d+) loop closures, (\d+) edges rejected, (\d+) poses flagged",
                   s) or [None] * 4
        g.add("pose graph: loop closures", "edges", RIG_DOC, r[1])
        g.add("pose graph: poses flagged", "poses", RIG_DOC, r[3])
        if "rig calibration:" not in s:
            g.notes.append(f"run {i}: calibrate-rig found no rig (exit 5): the figures are the nominal rig's")
        if status != 0:
            g.notes.append(f"run {i}: exit {status} after its summary ({work}/run{i}.out)")


FUSION_DOC = "README, Benchmarks; docs/colour.md, Benchmark"


def parse_fusion(g: Group, work: Path):
    agree = []
    for i, status, _, _ in g.runs:
        t = (work / f"run{i}.out").read_text(errors="replace")
        th = search(r"map: \d+ points, radius [\d.]+ m, (\d+) threads", t)
        T = th[0] if th else "T"
        r = search(r"lasercam sorted grid, \d+ threads: " + NUM + " s; 1 thread: " + NUM + " s", t) or [None] * 2
        g.add(f"lasercam fusion, {T} threads", "s", FUSION_DOC, r[0])
        g.add("lasercam fusion, 1 thread", "s", FUSION_DOC, r[1])
        r = search(r"radiusSearch, \d+ threads: " + NUM + " s; 1 thread: " + NUM + " s", t) or [None] * 2
        g.add(f"PCL KdTreeFLANN fusion, {T} threads", "s", FUSION_DOC, r[0])
        g.add("PCL KdTreeFLANN fusion, 1 thread", "s", FUSION_DOC, r[1])
        r = search(r"ratio at equal threads: " + NUM + r"x faster than PCL on \d+ threads each, " + NUM +
                   "x on 1 thread", t) or [None] * 2
        g.add("ratio PCL / lasercam fusion, 1 thread each", "x", FUSION_DOC, r[1])
        g.add(f"ratio PCL / lasercam fusion, {T} threads each", "x", FUSION_DOC, r[0])
        r = search(r"ratio ours on \d+ threads / PCL on 1 thread: " + NUM + "x", t)
        g.add(f"ratio PCL 1 thread / lasercam {T} threads", "x", FUSION_DOC, r and r[0])
        r = search(r"voxels \(V = [\d.]+ m\): lasercam (\d+) voxels in " + NUM + r" s on 1 thread.*"
                   r"pcl::VoxelGrid \(1 thread\) \d+ in " + NUM + r" s \(ratio at 1 thread " + NUM + "x", t) \
            or [None] * 4
        g.add("lasercam voxels, 1 thread", "s", FUSION_DOC, r[1])
        g.add("pcl::VoxelGrid, 1 thread", "s", FUSION_DOC, r[2])
        g.add("ratio pcl::VoxelGrid / lasercam voxels, 1 thread each", "x", FUSION_DOC, r[3])
        r = search(r"memcpy of 256 MiB.*: " + NUM + " GB/s read\\+written on 1 thread", t)
        g.add("memcpy 256 MiB, 1 thread", "GB/s", "docs/figures.md, Colour fusion", r and r[0])
        m = search(r"neighbour counts differ at (\d+) points, colours differ by > [\d.]+ at (\d+) points", t)
        v = search(r"matched (\d+), centroids differ at (\d+), colours at (\d+)", t)
        ok = "OK: outputs agree" in t and status == 0
        agree.append(ok)
        if not ok:
            g.notes.append(f"run {i}: outputs did NOT agree (exit {status}; counts/colours differ at "
                           f"{m}, voxels {v}; {work}/run{i}.out)")
    if agree:
        g.notes.append(f"Outputs agreed (the benchmark's `OK: outputs agree`, exit 0) in {sum(agree)} "
                       f"of {len(agree)} runs.")


REG_DOC = "docs/registration.md, Benchmark"


def parse_registration(g: Group, work: Path, src: Path):
    sys.path.insert(0, str(src / "bench" / "registration"))
    import summarise_runs  # the runs' rows and their summary table, read as it reads them

    files = [work / f"run{i}.out" for i, _, _, _ in g.runs]
    tables = []
    for i, status, _, _ in g.runs:
        p = work / f"run{i}.out"
        rows = summarise_runs.read_rows(p)
        if not rows:
            g.notes.append(f"run {i}: exit {status}, no result rows ({p})")
            continue
        tables.append(rows)
        for line in p.read_text(errors="replace").splitlines():
            if re.search(r"not found|unreadable|not run:|could not pin|SKIPPED", line):
                note = f"run {i}: {' '.join(line.split())}"
                if note.split(":", 1)[1] not in " ".join(n.split(":", 1)[1] for n in g.notes):
                    g.notes.append(note)
        if status != 0:
            g.notes.append(f"run {i}: exit {status} ({p})")
    keys = []
    for rows in tables:
        for pair, block, method in rows:
            if (pair, block) not in keys:
                keys.append((pair, block))
    for rows in tables:
        for pair, block in keys:
            ours = rows.get((pair, block, "planes+icp"))
            g.add(f"{pair} {block}: planes+icp, median of the run", "ms", REG_DOC,
                  f"{ours['ms_med']:.1f}" if ours else None)
            for peer in ("small_gicp", "pcl_gicp"):  # pcl_icp: in the summary below
                other = rows.get((pair, block, peer))
                name = f"{pair} {block}: ratio {peer} / planes+icp"
                if ours and other and ours["ms_med"] > 0:
                    g.add(name, "x", REG_DOC, f"{other['ms_med'] / ours['ms_med']:.2f}")
                elif ours and other is None and name not in g.figures:
                    pass  # the peer does not run in this block (PCL: 1t only)
    for name in [n for n, f in g.figures.items() if not f.values]:
        del g.figures[name]
    if tables:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            summarise_runs.main([str(p) for p in files if summarise_runs.read_rows(p)])
        g.extra = ("<details><summary>Every method, as `python3 bench/registration/summarise_runs.py "
                   "RUN...` gives it (errors: the last run's)</summary>\n\n" + buf.getvalue().rstrip() +
                   "\n\n</details>")


SWEEP_DOC = "README, Benchmarks; docs/sweeps.md, Speed"


def parse_sweeps(g: Group, work: Path):
    for i, status, _, _ in g.runs:
        t = (work / f"run{i}.out").read_text(errors="replace")
        found = False
        for line in t.splitlines():
            m = re.match(r"(baseline|assemble_sweep) (\(.*?\)) +" + NUM + r" +\( *" + NUM +
                         r"\) Mpoints/s +\d+ points +" + NUM + "x baseline", line)
            if not m:
                continue
            found = True
            label = f"{m.group(1)} {m.group(2)}"
            g.add(f"{label}, per CPU-second", "Mpoints/s", SWEEP_DOC, m.group(3))
            if m.group(1) != "baseline":
                g.add(f"{label} / baseline", "x", SWEEP_DOC, m.group(5))
        if not found or status != 0:
            g.notes.append(f"run {i}: exit {status}{'' if found else ', no result lines'} "
                           f"({work}/run{i}.out)")


DAEMON_DOC = "docs/daemon.md, Testing and figures"


def parse_daemon(g: Group, work: Path):
    for i, status, _, _ in g.runs:
        t = (work / f"run{i}.out").read_text(errors="replace")
        if status == 77:
            continue
        got = False
        for name in ("full", "sick-only"):
            head = search(re.escape(name) + r": lasercamd streaming .* for " + NUM + r" s: (\d+) scans "
                          r"published in the window \(" + NUM + r" per s", t)
            body = search(re.escape(name) + r": lasercamd streaming.*\n +CPU " + NUM + " s = " + NUM +
                          r" % of one core; (?:" + NUM + r" CPU s per 1000 scans|no scans[^;]*); " + NUM +
                          r" context switches/s, " + NUM + r" of them wake-ups \(voluntary\); peak RSS " +
                          NUM + " MB", t)
            got = got or bool(body)
            head = head or [None] * 3
            body = body or [None] * 6
            g.add(f"{name}: CPU", "% of one core", DAEMON_DOC, body[1])
            g.add(f"{name}: CPU per 1000 scans", "CPU s", DAEMON_DOC, body[2])
            g.add(f"{name}: scans published in the window", "per s", DAEMON_DOC, head[2])
            g.add(f"{name}: context switches", "per s", DAEMON_DOC, body[3])
            g.add(f"{name}: of them wake-ups (voluntary)", "per s", DAEMON_DOC, body[4])
            g.add(f"{name}: peak RSS", "MB", DAEMON_DOC, body[5])
        idle = search(r"idle: baseline.*\n +CPU " + NUM + " s = " + NUM + r" % of one core; " + NUM +
                      r" context switches/s, " + NUM + r" of them wake-ups \(voluntary\); peak RSS " + NUM +
                      " MB", t) or [None] * 5
        g.add("idle: CPU", "% of one core", DAEMON_DOC, idle[1])
        g.add("idle: context switches", "per s", DAEMON_DOC, idle[2])
        g.add("idle: of them wake-ups (voluntary)", "per s", DAEMON_DOC, idle[3])
        g.add("idle: peak RSS", "MB", DAEMON_DOC, idle[4])
        if not got or status != 0:
            g.notes.append(f"run {i}: exit {status}{'' if got else ', no result lines'} ({work}/run{i}.out)")


MAP_DOC = 'docs/figures.md, "`lasercam map` on a building"'


def parse_map(g: Group, work: Path):
    text = "".join((work / f"run{i}.out").read_text(errors="replace") for i, _, _, _ in g.runs)
    rec = search(r"recorded in (\d+) s", text)
    if rec:
        g.notes.append(f"The log was recorded once, in {rec[0]} s (offline), and mapped in every run.")
    n = 0
    for m in re.finditer(r"run (\d+): (\d+) sweeps, recording " + NUM + " s, map " + NUM + r" s \(" + NUM +
                         r" of the recording\), peak memory " + NUM + r" MB \(GNU time " + NUM +
                         r" MB\), exit (\d+) \((\d+) poses flagged\), ATE " + NUM + " cm", text):
        n += 1
        g.add("recording length", "s", MAP_DOC, m.group(3))
        g.add("lasercam map, wall", "s", MAP_DOC, m.group(4))
        g.add("map time / recording time", "ratio", MAP_DOC, m.group(5))
        g.add("peak memory (GNU time)", "MB", MAP_DOC, m.group(7))
        g.add("poses flagged", "poses", MAP_DOC, m.group(9))
        g.add("ATE, first-pose frame", "cm", MAP_DOC, m.group(10))
    for m in re.finditer(r"CPU " + NUM + r" s in all, " + NUM + " cores busy on average", text):
        g.add("lasercam map, CPU in all", "s", MAP_DOC, m.group(1))
        g.add("cores busy on average", "cores", MAP_DOC, m.group(2))
    aims = re.findall(r"aims: within the recording time (met|NOT MET); within 2 GB (met|NOT MET)", text)
    if aims:
        g.notes.append(f"Aims (issue 19): the map within the recording time met in "
                       f"{sum(a == 'met' for a, _ in aims)} of {len(aims)} runs, within 2 GB in "
                       f"{sum(b == 'met' for _, b in aims)} of {len(aims)}.")
    g.notes.append(f"{n} map run(s) parsed of the {g.meta.get('runs_wanted', '?')} asked for.")
    for i, status, _, _ in g.runs:
        if status != 0:
            g.notes.append(f"exit {status} ({work}/run{i}.out, .err)")


# ---- the table ------------------------------------------------------------------------------

def machine() -> str:
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    ram = "?"
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                ram = f"{int(line.split()[1]) / 1024 / 1024:.1f} GiB"
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {ram} RAM, {platform.system()} {platform.release()}"


def fmt(values: list, pick) -> str:
    decimals = max(d for _, d in values)
    return f"{pick([v for v, _ in values]):.{decimals}f}"


def section(g: Group, args, src: Path) -> str:
    out = [f"<!-- bench/figures group {g.name} -->", f"### {TITLES[g.name]}", ""]
    when = g.meta.get("started", "?").replace("T", " ").replace("Z", " UTC")
    if "not_run" in g.meta:
        out += [f"{when}, commit {g.meta.get('commit', '?')}: **not run: {g.meta['not_run']}**.", ""]
        out.append(f"<!-- bench/figures group {g.name} end -->")
        return "\n".join(out)
    statuses = ", ".join(f"run {i}: exit {s}, {w:.0f} s, load after {l}" for i, s, w, l in g.runs)
    out += [f"{when} to {g.meta.get('finished', '?').replace('T', ' ').replace('Z', ' UTC')}, commit "
            f"{g.meta.get('commit', '?')}, binaries from `{args.build}`; {machine()}.",
            f"Load average {g.meta.get('load_before', '?')} before, {g.meta.get('load_after', '?')} "
            f"after; {statuses}.", "", "```sh", g.meta.get("command", "?"), "```", ""]
    skipped = [i for i, s, _, _ in g.runs if s == 77]
    if skipped and not any(f.values for f in g.figures.values()):
        reason = ""
        for i in skipped:
            for p in (args.work / g.name / f"run{i}" / "record-calibration-room" / "SKIPPED",
                      args.work / g.name / f"run{i}" / "record-corridor-loop" / "SKIPPED",
                      args.work / g.name / f"run{i}.out"):
                if p.is_file() and p.read_text().strip():
                    reason = p.read_text().strip().splitlines()[-1]
                    break
        out += [f"**not run: {reason or 'the tool exited 77 (skipped)'}**.", ""]
    elif not any(f.values for f in g.figures.values()):
        out += ["**No figures: no run printed one (the notes say why).**", ""]
    else:
        out += ["| figure | unit | N | min | median | max | backs |",
                "| --- | --- | ---: | ---: | ---: | ---: | --- |"]
        for f in g.figures.values():
            if f.values:
                out.append(f"| {f.name} | {f.unit} | {len(f.values)} | {fmt(f.values, min)} | "
                           f"{fmt(f.values, statistics.median)} | {fmt(f.values, max)} | {f.claim} |")
            else:
                out.append(f"| {f.name} | {f.unit} | 0 | - | - | - | {f.claim} (no run printed it) |")
        out.append("")
    for i, status, _, _ in g.runs:
        err = args.work / g.name / f"run{i}.err"
        if status not in (0, 77) and err.is_file() and err.read_text(errors="replace").strip():
            g.notes.append(f"run {i} (exit {status}), the last line on stderr: "
                           f"`{err.read_text(errors='replace').strip().splitlines()[-1].strip()}`")
    for n in g.notes:
        out += [f"- {n}"]
    if g.notes:
        out.append("")
    if g.extra:
        out += [g.extra.rstrip(), ""]
    out.append(f"<!-- bench/figures group {g.name} end -->")
    return "\n".join(out)


def old_sections(block: str) -> dict:
    found = {}
    for m in re.finditer(r"<!-- bench/figures group (\w+) -->\n.*?<!-- bench/figures group \1 end -->",
                         block, re.S):
        found[m.group(1)] = m.group(0)
    return found


def write(args) -> int:
    src = args.src
    text = args.out.read_text() if args.out.is_file() else "# Figures\n"
    if (BEGIN in text) != (END in text):
        print(f"figures_table.py: {args.out}: has only one of '{BEGIN}' and '{END}'", file=sys.stderr)
        return 3
    kept = old_sections(text[text.index(BEGIN):text.index(END)]) if BEGIN in text else {}
    sections = {}
    for name in args.groups:
        d = args.work / name
        if not (d / "meta").is_file():
            print(f"figures_table.py: {d}/meta: missing (bench/figures did not run {name})",
                  file=sys.stderr)
            return 3
        meta, runs = read_meta(d / "meta")
        meta["runs_wanted"] = str(args.runs)
        g = Group(name, meta, runs)
        if "not_run" not in meta:
            if name == "registration":
                parse_registration(g, d, src)
            else:
                globals()[f"parse_{name}"](g, d)
        sections[name] = section(g, args, src)
    body = []
    for name in GROUPS:
        if name in sections:
            body.append(sections[name])
        elif name in kept:
            body.append(kept[name])
        else:
            body.append(f"<!-- bench/figures group {name} -->\n### {TITLES[name]}\n\n"
                        f"not run: not measured yet (`bench/figures --only {name}`).\n\n"
                        f"<!-- bench/figures group {name} end -->")
    block = "\n".join([
        BEGIN,
        "## Figures rerun by `bench/figures`",
        "",
        "Written by `bench/figures` (bench/README.md; do not edit by hand, rerun it): each group's "
        "runs, the figures' min / median / max over them (N: the runs that printed the figure), and "
        "the claim in the docs each backs. Every section gives its own date, commit, machine and "
        "command, since `--only` reruns some groups and keeps the others.",
        "",
        "\n\n".join(body),
        END,
    ])
    if BEGIN in text:
        text = text[:text.index(BEGIN)] + block + text[text.index(END) + len(END):]
    else:
        # First time: after the title and the intro paragraph.
        lines = text.split("\n")
        at = 1
        while at < len(lines) and not lines[at].strip():
            at += 1
        while at < len(lines) and lines[at].strip() and not lines[at].startswith("#"):
            at += 1
        text = "\n".join(lines[:at]) + "\n\n" + block + "\n" + "\n".join(lines[at:])
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(args.out)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--src", type=Path, required=True)
    ap.add_argument("--work", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--runs", type=int, required=True)
    ap.add_argument("--groups", required=True)
    args = ap.parse_args(argv)
    args.groups = [g for g in args.groups.split(",") if g]
    unknown = [g for g in args.groups if g not in GROUPS]
    if unknown:
        print(f"figures_table.py: unknown group(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    return write(args)


if __name__ == "__main__":
    sys.exit(main())
