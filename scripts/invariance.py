#!/usr/bin/env python3
"""Does q_u/c move when what should not matter changes?

    python3 scripts/invariance.py [--jobs 2] [--set key=value ...] [--out results/invariance]

Runs the default case (0.5 m quads, large deformation, self-weight) by both
schemes, and beside it what must give the same answer:
- 1, 2 and 4 kPa steps;
- the footing made dimensionally identical: c = 50 kPa, E = 100 MPa and
  density 900 kg/m3 (E/c and gamma B/c as the default's), in 1 and 2 kPa
  steps (2 and 4 kPa of the default's);
- one Gmsh mesh numbered two ways (MSH 4.1 ASCII and MSH 2.2 binary);
- gravity perturbed by a relative 1e-13 to 3e-13 (rounding);
- ten times tighter tolerances.
Each q_u is mpm's one reading (src/solver/limit.rs), with its bracket.
Prints the table and, per scheme and over both, the spread: the error bar
of a q_u quoted at these settings. --set applies to every run.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
import make_meshes  # noqa: E402

G = 9.81
SCALED = ["materials.0.cohesion=50e3", "materials.0.E=100e6", "materials.0.density=900", "load.max=350e3"]
TIGHT = {
    "explicit": ["solver.force_tolerance=0.001", "solver.energy_tolerance=0.001"],
    "implicit": ["solver.newton_tolerance=1e-9", "ultimate.bracket=1e-4"],
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], help="an override for every run, key=value")
    ap.add_argument("--schemes", nargs="+", default=["explicit", "implicit"], choices=["explicit", "implicit"])
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "invariance"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    common.build()
    meshes = os.path.join(a.out, "meshes")
    for d in ("41", "22"):
        os.makedirs(os.path.join(meshes, d), exist_ok=True)
    m41 = make_meshes.make("quad", 0.5, os.path.join(meshes, "41"), "4.1", False)
    m22 = make_meshes.make("quad", 0.5, os.path.join(meshes, "22"), "2.2", True)
    # EVS by name, as the fig6 case: the documented tables were made with it
    off = ["solver.evs=true", "output.particles=false", "output.grid=false"] + a.set
    fig6 = os.path.join(common.ROOT, "cases", "footing-fig6-quad-0.5.toml")
    variants = [
        ("default, 2 kPa steps", None, []),
        ("1 kPa steps", None, ["load.increment=1e3"]),
        ("4 kPa steps", None, ["load.increment=4e3"]),
        ("identical footing (c 50 kPa), 1 kPa steps", None, SCALED + ["load.increment=1e3"]),
        ("identical footing (c 50 kPa), 2 kPa steps", None, SCALED + ["load.increment=2e3"]),
        ("Gmsh 0.5 m quads, MSH 4.1 ASCII", fig6, [f"mesh.file={os.path.abspath(m41)}"]),
        ("Gmsh 0.5 m quads, MSH 2.2 binary", fig6, [f"mesh.file={os.path.abspath(m22)}"]),
    ]
    for k in range(1, 4):
        eps = (-1) ** k * 1e-13 * k
        variants.append((f"gravity x (1 {eps:+.0e})", None, [f"gravity.g={G * (1 + eps)!r}"]))
    specs, index = [], []
    for scheme in a.schemes:
        for label, case, sets in variants + [("tighter tolerance", None, TIGHT[scheme])]:
            name = f"{scheme}-{len(index)}"
            specs.append((name, a.out, case, off + [f"solver.scheme={scheme}"] + sets))
            index.append((scheme, label))
    results = common.run_all(a.jobs, specs)
    rows = []
    print()
    print("| scheme | run | q_u/c | bracket to | ended by | tangent q_u/c | load steps | work | wall s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for (scheme, label), r in zip(index, results):
        d = common.describe(r)
        work = f"{r.get('time_steps', 0):,} steps" if scheme == "explicit" else f"{r.get('newton_iterations', 0)} iterations"
        print(f"| {scheme} | {label} | {d['qu_over_c'][:6] or 'none'} | {d['qu_high'][:6]} | {d['definition']} | "
              f"{d['tangent_over_c'][:6]} | {r.get('load_steps', '')} | {work} | {r['wall']:.1f} |")
        rows.append({"scheme": scheme, "run": label, **d})
    common.write_csv(os.path.join(a.out, "invariance.csv"), rows,
                     ["scheme", "run", "name", "qu_over_c", "qu_high", "definition", "tangent_over_c", "error",
                      "wall_s", "time_steps", "status"])
    print()
    every = []
    for scheme in a.schemes:
        qs = [common.answer(r) for (s, label), r in zip(index, results) if s == scheme and label != "tighter tolerance"]
        qs = [q for q in qs if q]
        if len(qs) < 2:
            print(f"{scheme}: too few answers")
            continue
        every += qs
        tight = next((common.answer(r) for (s, label), r in zip(index, results)
                      if s == scheme and label == "tighter tolerance"), None)
        line = f"{scheme}: q_u/c {min(qs):.4f} to {max(qs):.4f} over {len(qs)} runs, a spread of {100 * (max(qs) / min(qs) - 1):.2f}%"
        if tight:
            line += f"; tighter: {tight:.4f}, the runs within {100 * max(abs(q / tight - 1) for q in qs):.2f}% of it"
        print(line)
    if every:
        print(f"both schemes: {min(every):.4f} to {max(every):.4f}, a spread of {100 * (max(every) / min(every) - 1):.2f}%")


if __name__ == "__main__":
    main()
