#!/usr/bin/env python3
"""Local against adaptive damping: time steps to the answer and q_u/c.

    python3 scripts/damping.py [--jobs 2] [--out results/damping]

Four footings (0.5 m block quads, 0.5 m Gmsh triangles, 1.0 m and 0.2 m Gmsh
quads) at the benchmark's tolerance 0.01 and at 0.001, each with local
damping 0.75 and with `solver.adaptive_damping`, all stopping 5 load steps
after the tangent collapse. Prints q_u/c, time steps and wall time of each
pair, and the change in time steps.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
import make_meshes  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "damping"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    common.build()
    mesh = lambda kind, h: f"mesh.file={os.path.abspath(make_meshes.make(kind, h, a.out))}"  # noqa: E731
    footings = [
        ("0.5 m quads (block)", []),
        ("0.5 m triangles (Gmsh)", [mesh("tri", 0.5)]),
        ("1.0 m quads (Gmsh)", [mesh("quad", 1.0)]),
        ("0.2 m quads (Gmsh)", [mesh("quad", 0.2)]),
    ]
    # EVS by name: the documented tables were made with it
    common_sets = ["solver.scheme=explicit", "solver.evs=true", "output.particles=false", "output.grid=false",
                   "stop.steps_after_collapse=5"]
    specs = []
    for tol in ("0.01", "0.001"):
        for k, (_, msets) in enumerate(footings):
            for damping in ("local", "adaptive"):
                sets = common_sets + msets + [f"solver.force_tolerance={tol}", f"solver.energy_tolerance={tol}",
                                              f"solver.adaptive_damping={'true' if damping == 'adaptive' else 'false'}"]
                specs.append((f"tol{tol}-{k}-{damping}", a.out, None, sets))
    results = {r["name"]: r for r in common.run_all(a.jobs, specs)}
    print()
    print("| footing | tolerance | q_u/c local | q_u/c adaptive | time steps local | adaptive | change | wall s local | adaptive |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for tol in ("0.01", "0.001"):
        for k, (name, _) in enumerate(footings):
            lo, ad = results[f"tol{tol}-{k}-local"], results[f"tol{tol}-{k}-adaptive"]
            q = lambda r: f"{r['qu_over_c']:.2f}" if r.get("qu_over_c") else "none"  # noqa: E731
            change = 100 * (ad.get("time_steps", 0) / max(lo.get("time_steps", 1), 1) - 1)
            print(f"| {name} | {tol} | {q(lo)} | {q(ad)} | {lo.get('time_steps', 0):,} | {ad.get('time_steps', 0):,} "
                  f"| {change:+.0f}% | {lo['wall']:.1f} | {ad['wall']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
