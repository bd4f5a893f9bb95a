#!/usr/bin/env python3
"""Does q_u/c move when what should not matter changes?

    python3 scripts/invariance.py [--jobs 2] [--set key=value ...] [--out results/invariance]

Runs the default case and, at the same settings, what must give the same
answer: 1 kPa steps instead of 2, a dimensionally identical footing (c = 50
kPa, E = 100 MPa, rho = 1500 kg/m3, 1 kPa steps), the same Gmsh mesh (0.5 m
quads) numbered two ways (MSH 4.1 ASCII and 2.2 binary), and gravity
perturbed by a relative 1e-13 to 6e-13 (rounding). Then the default case at
a ten times tighter tolerance, the answer the others should have. Prints
each run and the spread of q_u/c over the runs at the default settings: the
error bar of a q_u quoted at them. --set applies to every run (to compare
settings: --set solver.criterion=total).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
import make_meshes  # noqa: E402

G = 9.81


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], help="an override for every run, key=value")
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "invariance"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    common.build()
    meshes = os.path.join(a.out, "meshes")
    for d in ("41", "22"):
        os.makedirs(os.path.join(meshes, d), exist_ok=True)
    m41 = make_meshes.make("quad", 0.5, os.path.join(meshes, "41"), "4.1", False)
    m22 = make_meshes.make("quad", 0.5, os.path.join(meshes, "22"), "2.2", True)
    off = ["output.particles=false", "output.grid=false"] + a.set
    fig6 = os.path.join(common.ROOT, "cases", "footing-fig6-quad-0.5.toml")
    runs = [
        ("default", None, []),
        ("1 kPa steps", None, ["load.increment=1e3"]),
        ("scaled footing: c 50 kPa, E 100 MPa, rho 1500, 1 kPa steps", None,
         ["materials.0.cohesion=50e3", "materials.0.E=100e6", "materials.0.density=1500", "load.increment=1e3",
          "load.max=350e3"]),
        ("Gmsh 0.5 m quads, MSH 4.1 ASCII", fig6, [f"mesh.file={os.path.abspath(m41)}"]),
        ("Gmsh 0.5 m quads, MSH 2.2 binary", fig6, [f"mesh.file={os.path.abspath(m22)}"]),
    ]
    for k in range(1, 7):
        eps = (-1) ** k * 1e-13 * k
        runs.append((f"gravity x (1 {eps:+.0e})", None, [f"gravity.g={G * (1 + eps)!r}"]))
    runs.append(("default, tolerance / 10", None, ["solver.force_tolerance=0.001", "solver.energy_tolerance=0.001"]))
    specs = [(f"run{k}", a.out, case, off + sets) for k, (_, case, sets) in enumerate(runs)]
    results = common.run_all(a.jobs, specs)
    print()
    print("| run | q_u/c (tangent) | q_u/c (convergence) | load steps | time steps | wall s |")
    print("| --- | --- | --- | --- | --- | --- |")
    qs = []
    for (label, _, _), r in zip(runs, results):
        q, qc = r.get("qu_over_c"), r.get("qu_convergence_over_c")
        fmt = lambda v: f"{v:.3f}" if v else "none"
        print(f"| {label} | {fmt(q)} | {fmt(qc)} | {r.get('load_steps', '')} | {r.get('time_steps', 0):,} | "
              f"{r.get('wall_seconds', 0):.1f} |")
        if q and not label.startswith("default, tolerance"):
            qs.append(q)
    tight = results[-1].get("qu_over_c")
    spread = 100 * (max(qs) - min(qs)) / min(qs)
    print()
    print(f"q_u/c over the {len(qs)} runs at these settings: {min(qs):.3f} to {max(qs):.3f}, a spread of {spread:.2f}%")
    if tight:
        far = max(abs(q / tight - 1) for q in qs) * 100
        print(f"at a ten times tighter tolerance: {tight:.3f}; the runs are within {far:.2f}% of it")


if __name__ == "__main__":
    main()
