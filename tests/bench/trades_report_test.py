#!/usr/bin/env python3
"""bench/trades_report.py on a small raw input: the report and figures are written, and the
Pareto front is marked (a point another point beats on both time and error is dominated)."""
import json, os, subprocess, sys, tempfile

here = os.path.dirname(os.path.abspath(__file__))
script = os.path.join(here, "..", "..", "bench", "trades_report.py")
sys.path.insert(0, os.path.dirname(script))
import trades_report  # noqa: E402

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


# The front itself: (time, error).
dom = trades_report.pareto([(1.0, 0.1), (2.0, 0.05), (3.0, 0.2), (2.0, 0.05), (0.5, 0.3), (4.0, 0.05)])
check(dom[0] is None and dom[1] is None and dom[4] is None, f"front points marked dominated: {dom}")
check(dom[2] is not None, f"(3, 0.2) is beaten by (1, 0.1) and (2, 0.05) but was on the front: {dom}")
check(dom[3] is None, f"an equal point does not dominate its twin: {dom}")
check(dom[5] == 1, f"(4, 0.05) is dominated by (2, 0.05) (equal error, slower): {dom}")

rows = [
    {"family": "ao", "scene": "s 8x8", "setting": "fast", "cpu": 0.1, "wall": 0.06, "threads": 2,
     "error": 0.02, "error_max": 0.5, "reference": "ref", "reference_noise": 0.001, "marks": ["draft"]},
    {"family": "ao", "scene": "s 8x8", "setting": "slow-bad", "cpu": 0.4, "wall": 0.2, "threads": 2,
     "error": 0.03, "error_max": 0.6, "reference": "ref", "reference_noise": 0.001, "marks": ["default"]},
    {"family": "ao", "scene": "s 8x8", "setting": "slow-good", "cpu": 0.8, "wall": 0.4, "threads": 2,
     "error": 0.0, "error_max": 0.0, "reference": "ref", "reference_noise": 0.001, "marks": ["final"],
     "commit": "abc1234"},
]
with tempfile.TemporaryDirectory() as work:
    raw = os.path.join(work, "raw.jsonl")
    with open(raw, "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    run = subprocess.run([sys.executable, script, raw, work, "--note", "test input"],
                         capture_output=True, text=True)
    check(run.returncode == 0, f"report failed: {run.stderr}")
    check(os.path.getsize(os.path.join(work, "trades", "ao.png")) > 1000, "no ao.png")
    md = open(os.path.join(work, "trades.md")).read()
    line = {r["setting"]: next(l for l in md.splitlines() if l.startswith(f"| {r['setting']} |")) for r in rows}
    check("| dominated by fast |" in line["slow-bad"], f"slow-bad not dominated: {line['slow-bad']}")
    check("| front |" in line["fast"] and "| front |" in line["slow-good"], f"front rows: {line}")
    check("| default |" in line["slow-bad"] and "| final |" in line["slow-good"], f"marks: {line}")
    check("its noise 0.001" in md, "the reference noise is not stated")
    check("Binaries of abc1234." in md, "the commit of the binaries is not stated")

if failures:
    print("\n".join("FAIL: " + f for f in failures))
    sys.exit(1)
print("trades_report: ok")
