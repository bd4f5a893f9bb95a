#!/usr/bin/env python3
"""How far q_u/c moves when only the rounding changes.

    python3 scripts/roundoff.py [--runs 8] [--jobs 2] [--mpm BINARY] [--out results/roundoff]

Runs the default case (0.5 m quads) with gravity perturbed by a relative
1e-13 .. 1e-12, far below any physical meaning, at the benchmark's tolerance
0.01 and at 0.001. Any change of the time step's arithmetic (the order of a
sum, sqrt for hypot) perturbs the run as much; the spread printed is what
"the same q_u/c" can mean at each tolerance. --mpm runs another build (an
older commit's, say) instead of building this one, to compare the bands.
"""
import argparse
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()

G = 9.81


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--mpm", help="an mpm binary to run instead of this checkout's")
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "roundoff"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.mpm:
        common.MPM = os.path.abspath(a.mpm)
    else:
        common.build()
    # EVS by name: the documented tables were made with it
    off = ["solver.scheme=explicit", "solver.evs=true", "output.particles=false", "output.grid=false"]
    specs = []
    for tol in ("0.01", "0.001"):
        for k in range(a.runs):
            eps = 0.0 if k == 0 else (-1) ** k * 1e-13 * k
            g = repr(G * (1.0 + eps))
            sets = off + [f"gravity.g={g}", f"solver.force_tolerance={tol}", f"solver.energy_tolerance={tol}"]
            specs.append((f"tol{tol}-{k}", a.out, None, sets))
    results = common.run_all(a.jobs, specs)
    print()
    print("| tolerance | runs | q_u/c min | max | spread | tangent q_u/c min | max | time steps (mean) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for tol in ("0.01", "0.001"):
        rs = [r for r in results if r["name"].startswith(f"tol{tol}-")]
        qs = [r["qu_over_c"] for r in rs if r.get("qu_over_c")]
        qc = [r["qu_tangent_over_c"] for r in rs if r.get("qu_tangent_over_c")]
        steps = statistics.mean(r.get("time_steps", 0) for r in rs)
        if not qs:
            print(f"| {tol} | {len(rs)} | no ultimate load reached | | | | | |")
            continue
        spread = 100 * (max(qs) - min(qs)) / min(qs)
        print(f"| {tol} | {len(qs)} | {min(qs):.4f} | {max(qs):.4f} | {spread:.2f}% | {min(qc):.4f} | {max(qc):.4f} | {steps:,.0f} |")


if __name__ == "__main__":
    main()
