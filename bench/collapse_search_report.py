#!/usr/bin/env python3
"""Side-by-side table of bench_collapse --search both: per input, keys and K, the greedy's and the
queue's collapse time and flattened error (max, mean, p99; probe mean, p99), and the queue's
error as a multiple of the greedy's (mean and p99; '-' where both are 0).
   collapse_search_report.py RESULTS.jsonl"""
import json
import sys


def fmt(v):
    if v == 0:
        return "0"
    return f"{v:.2g}" if v < 0.01 else f"{v:.3f}"


def ratio(q, g):
    if g == 0 and q == 0:
        return "-"
    if g == 0:
        return "inf"
    return f"{q / g:.2f}"


rows = {}
order = []
for line in open(sys.argv[1]):
    r = json.loads(line)
    if r["k"] == 0:
        continue
    key = (r["input"], r["config"], r["k"])
    if key not in rows:
        rows[key] = {}
        order.append(key)
    rows[key][r["search"]] = r

worst = {"mean": 0.0, "p99": 0.0}
current = None
for key in order:
    inp, config, k = key
    both = rows[key]
    if "greedy" not in both or "queue" not in both:
        continue
    if inp != current:
        current = inp
        print(f"\n#### {inp}\n")
        print("| keys | K | greedy s | queue s | greedy max / mean / p99 | queue max / mean / p99 "
              "| probe mean / p99, greedy | probe mean / p99, queue | mean x | p99 x |")
        print("|---|---:|---:|---:|---|---|---|---|---:|---:|")
    g, q = both["greedy"], both["queue"]
    err = lambda r: f"{fmt(r['max'])} / {fmt(r['mean'])} / {fmt(r['p99'])}"
    probe = lambda r: f"{fmt(r['probe_mean'])} / {fmt(r['probe_p99'])}"
    rm, rp = ratio(q["mean"], g["mean"]), ratio(q["p99"], g["p99"])
    for name, v in (("mean", rm), ("p99", rp)):
        if v not in ("-", "inf"):
            worst[name] = max(worst[name], float(v))
    print(f"| {config} | {k} | {g['collapse_cpu_s']:.2f} | {q['collapse_cpu_s']:.2f} | {err(g)} "
          f"| {err(q)} | {probe(g)} | {probe(q)} | {rm} | {rp} |")
print(f"\nLargest ratio of the queue's error to the greedy's: mean {worst['mean']:.2f}, "
      f"p99 {worst['p99']:.2f} (times are CPU seconds over all threads).")
