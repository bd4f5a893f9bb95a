#!/usr/bin/env python3
"""Time to the answer: the same footing with and without the early stop, on the 0.5 m block quads and the 0.2 m Gmsh quads.

    python3 scripts/time_to_answer.py [--out results/time_to_answer]

Prints a table: q_u/c, load steps, time steps and wall time of each run, and
the share of the time steps spent after the collapse.
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
import make_meshes  # noqa: E402

VARIANTS = [
    ("none", []),
    ("steps_after_collapse=5", ["stop.steps_after_collapse=5"]),
]


def after_collapse(out, q):
    rows = list(csv.DictReader(open(os.path.join(out, "load_displacement.csv"))))
    total = sum(int(r["time_steps"]) for r in rows)
    late = sum(int(r["time_steps"]) for r in rows if float(r["pressure_kpa"]) > q)
    return late / total if total else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "time_to_answer"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    common.build()
    fine = make_meshes.make("quad", 0.2, a.out)
    meshes = [("default, 0.5 m quads", []), ("0.2 m quads (Gmsh)", [f"mesh.file={os.path.abspath(fine)}"])]
    # EVS by name: the documented tables were made with it
    off = ["solver.scheme=explicit", "solver.evs=true", "output.particles=false", "output.grid=false"]
    print("| case | change | q_u/c | load steps | time steps | wall s | steps after collapse |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for mesh, msets in meshes:
        for k, (name, sets) in enumerate(VARIANTS):
            tag = f"{'fine' if msets else 'default'}-{k}"
            r = common.run(tag, a.out, None, msets + sets + off, threads=0)
            q = r.get("qu_over_c")
            share = after_collapse(r["out"], r["qu_kpa"]) if q else 0.0
            print(f"| {mesh if k == 0 else ''} | {name} | {q:.2f} | {r['load_steps']} | {r['time_steps']:,} | {r['wall']:.1f} | {100 * share:.0f}% |", flush=True)


if __name__ == "__main__":
    main()
