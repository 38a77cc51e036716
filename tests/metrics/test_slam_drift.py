#!/usr/bin/env python3
"""scripts/slam-drift on made-up runs: a team whose estimates are the truth turned by a known angle
that grows 1 degree per 10 s window (and shifted) gives that rotation per window and nothing after
alignment; a metrics.csv without SLAM columns, a non-number and a missing file are refused by name.
Usage: test_slam_drift.py SCRIPT"""
import csv
import math
import os
import subprocess
import sys
import tempfile

script = sys.argv[1]
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


def write(dir_, header, rows):
    with open(os.path.join(dir_, "metrics.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def run(*args):
    return subprocess.run([script, *args], capture_output=True, text=True)


with tempfile.TemporaryDirectory() as d:
    header = ["time_s"] + [f"{p}_{r}" for r in ("r1", "r2")
                           for p in ("x_m", "y_m", "est_x_m", "est_y_m", "slam_yaw_error_rad")]
    rows = []
    for k in range(300):  # 30 s at 10 Hz: three windows
        t = 0.1 * k
        rot = math.radians(1.0 * (int(t // 10) + 1))  # estimates = R(-rot)·truth + shift
        row = [t]
        for r, (cx, cy) in (("r1", (2.0, 0.0)), ("r2", (0.0, 2.0))):
            a = 0.3 * t + (0.0 if r == "r1" else 1.5)
            gx, gy = cx + math.cos(a), cy + math.sin(a)
            ex = math.cos(rot) * gx + math.sin(rot) * gy + 0.05
            ey = -math.sin(rot) * gx + math.cos(rot) * gy - 0.02
            row += [gx, gy, ex, ey, -rot]
        rows.append(row)
    write(d, header, rows)
    p = run(d)
    check(p.returncode == 0, f"exit {p.returncode}: {p.stderr}")
    lines = [l for l in p.stdout.splitlines() if l.startswith("| ") and " s |" in l]
    check(len(lines) == 3, f"3 windows expected, got {len(lines)}:\n{p.stdout}")
    for i, l in enumerate(lines):
        cells = [c.strip() for c in l.strip("|").split("|")]
        rot = float(cells[2].rstrip("°"))
        after = float(cells[5].split()[0])
        yaw = float(cells[6].rstrip("°"))
        check(abs(rot - (i + 1)) < 0.05, f"window {i}: rotation {rot}, expected {i + 1}")
        check(after < 1e-3, f"window {i}: {after} m left after alignment")
        check(abs(yaw + (i + 1)) < 0.05, f"window {i}: mean yaw error {yaw}")
    p = run(d, "--window", "15")
    check(p.returncode == 0 and p.stdout.count(" s |") == 2, f"--window 15: {p.stdout}{p.stderr}")

    write(d, ["time_s", "x_m_r1", "y_m_r1"], [[0.0, 1.0, 2.0]])
    p = run(d)
    check(p.returncode != 0 and "not a SLAM run" in p.stderr, f"no SLAM columns: {p.stderr}")
    bad = [list(r) for r in rows[:3]]
    bad[1][3] = "x"
    write(d, header, bad)
    p = run(d)
    check(p.returncode != 0 and "metrics.csv:3" in p.stderr, f"non-number: {p.stderr}")
    p = run(os.path.join(d, "absent"))
    check(p.returncode != 0 and "cannot read" in p.stderr, f"missing file: {p.stderr}")
    p = run(d, "--window", "0")
    check(p.returncode != 0 and "--window" in p.stderr, f"window 0: {p.stderr}")

for f in failures:
    print("FAIL:", f)
print("slam-drift:", "FAILED" if failures else "passed")
sys.exit(1 if failures else 0)
