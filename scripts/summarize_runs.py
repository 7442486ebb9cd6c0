#!/usr/bin/env python3
"""Summarise `orilla run` output folders as one Markdown table (docs/method.md's comparisons).

usage: scripts/summarize_runs.py LABEL=DIR [LABEL=DIR ...]

Per run: steps and simulated time reached, mean wall time per step, max penetrating and lost
particles (phi < 0, outside the domain), mean overlapping particles (phi < R_f) and first-layer
gap (mean phi / R_f of the particles within 2 R_f of a surface) over the last half of the run,
max compression max(rho/rho0 - 1), max CFL, and whether it diverged (run.json's status).
"""
import csv
import json
import os
import sys


def summarize(label, folder):
    rows = list(csv.DictReader(open(os.path.join(folder, "metrics.csv"))))
    status = "?"
    try:
        status = json.load(open(os.path.join(folder, "run.json"))).get("status", "?")
    except (OSError, ValueError):
        pass
    if not rows:
        return f"| {label} | 0 | – | – | – | – | – | – | – | – | {status} |"
    half = rows[len(rows) // 2:]
    f = lambda r, k: float(r[k])
    mean = lambda rs, k: sum(f(r, k) for r in rs) / len(rs)
    return ("| {} | {} | {:.3g} | {:.3g} | {} | {} | {:.1f} | {:.3f} | {:.2%} | {:.2f} | {} |".format(
        label, len(rows), f(rows[-1], "time"), mean(rows, "ms_step"),
        max(int(r["penetrating"]) for r in rows), max(int(r["lost"]) for r in rows),
        mean(half, "overlapping"), mean(half, "first_layer_gap"),
        max(f(r, "density_error_max") for r in rows), max(f(r, "cfl_max") for r in rows), status))


def main():
    print("| run | steps | t [s] | ms/step | max penetrating | max lost | overlapping | "
          "first-layer gap [R_f] | max compression | max CFL | status |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for arg in sys.argv[1:]:
        label, folder = arg.split("=", 1)
        print(summarize(label, folder))


if __name__ == "__main__":
    main()
