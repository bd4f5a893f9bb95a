#!/usr/bin/env python3
"""CI's check of a study's output: a CSV row per case with finite numbers,
q_u/c inside the band README quotes for it, each q_u/c the one its run's
summary.json holds (the one reading, src/solver/limit.rs), and non-empty
PNGs.

    python3 scripts/check_study.py results/refine/refine.csv 4 results/refine/refine.png ...
        [--band cell_type=quad,cell_size=0.5:5.24:5.48 ...] [--runs DIR]

The runs are in DIR/<name> (default: the table's folder).

A band is `field=value[,field=value]:lo:hi`: the row whose fields have those
values must exist and have lo <= q_u/c <= hi; `:none` in place of lo:hi says
that the row must reach no ultimate load (a locking run).
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402


def main():
    args = sys.argv[1:]
    # --no-qu: rows whose run reached no ultimate load (a locking run) may leave it blank
    allow_no_qu = "--no-qu" in args
    args = [a for a in args if a != "--no-qu"]
    bands = []
    while "--band" in args:
        i = args.index("--band")
        bands.append(args[i + 1])
        del args[i:i + 2]
    runs = None
    if "--runs" in args:
        i = args.index("--runs")
        runs = args[i + 1]
        del args[i:i + 2]
    path, rows_wanted, pngs = args[0], int(args[1]), args[2:]
    runs = runs or os.path.dirname(os.path.abspath(path))
    rows = list(csv.DictReader(open(path)))
    fails = []
    if len(rows) != rows_wanted:
        fails.append(f"{path}: {len(rows)} rows, wanted {rows_wanted}")
    for k, r in enumerate(rows):
        for key in ("qu_over_c", "error", "wall_s", "time_steps", "particle_steps_per_s"):
            if key in ("qu_over_c", "error") and allow_no_qu and r.get("status") == "no ultimate load reached":
                continue
            # Newton iterations have no time-step speed
            if key == "particle_steps_per_s" and r.get(key) == "":
                continue
            try:
                v = float(r[key])
            except (KeyError, ValueError):
                fails.append(f"{path} row {k + 1}: {key} = {r.get(key)!r} is not a number ({r.get('status')})")
                continue
            if not math.isfinite(v):
                fails.append(f"{path} row {k + 1}: {key} = {v}")
    for b in bands:
        where, *limits = b.split(":")
        want = dict(kv.split("=", 1) for kv in where.split(","))
        match = [r for r in rows if all(_same(r.get(k), v) for k, v in want.items())]
        if len(match) != 1:
            fails.append(f"{path}: band {b}: {len(match)} rows match")
            continue
        q = match[0].get("qu_over_c", "")
        if limits == ["none"]:
            if q != "":
                fails.append(f"{path}: {where}: q_u/c = {q}, expected none (locking)")
            continue
        lo, hi = map(float, limits)
        if q == "" or not lo <= float(q) <= hi:
            fails.append(f"{path}: {where}: q_u/c = {q!r} outside the quoted band [{lo}, {hi}]")
    fails += [f"{path}: {m}" for m in common.check_against_summaries(path, runs)]
    if not any(r.get("name") for r in rows):
        fails.append(f"{path}: no name column to find the runs' summaries by")
    for p in pngs:
        if not os.path.isfile(p) or os.path.getsize(p) < 1000:
            fails.append(f"{p}: missing or empty")
        elif open(p, "rb").read(8) != b"\x89PNG\r\n\x1a\n":
            fails.append(f"{p}: not a PNG")
    for f in fails:
        print("FAIL:", f)
    checks = 1 + len(rows) + len(pngs) + len(bands)
    print(f"{checks - min(len(fails), checks)} passed, {min(len(fails), checks)} failed")
    sys.exit(1 if fails else 0)


def _same(got, want):
    """Equal as numbers where both are numbers (0.5 is 0.50), else as text."""
    try:
        return float(got) == float(want)
    except (TypeError, ValueError):
        return got == want


if __name__ == "__main__":
    main()
