#!/usr/bin/env python3
"""Implicit against explicit: the time to the converged answer, and where
the implicit solver's time goes.

    python3 scripts/implicit.py                  # default case, 0.2 m and 0.1 m Gmsh quads
    python3 scripts/implicit.py --meshes default # the quick version CI runs

For each mesh four runs, one at a time (so the timings do not share the
machine):
  explicit        the case's settings: 2 kPa steps, dynamic relaxation to 1%
  explicit tight  ten times tighter (1e-3); skipped at 0.1 m unless --tight-all
  implicit        20 kPa steps, Newton to 1e-8, the collapse bracketed to 0.1%
  implicit tight  2 kPa steps, Newton to 1e-10, bracketed to 0.01%
"Converged" is within 0.5% of the tight run of the same scheme. Prints a
table of q_u/c (mpm's one reading, with the top of its bracket and the
tangent q_u beside it), wall time, time steps or Newton iterations, the
speed-up, and the implicit's time by phase; writes it to --out (default
results/implicit) as implicit.csv and implicit.md.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
import make_meshes  # noqa: E402

RUNS = {
    "explicit": ["solver.scheme=explicit"],
    "explicit tight": ["solver.scheme=explicit", "solver.force_tolerance=1e-3", "solver.energy_tolerance=1e-3",
                       "solver.max_steps_per_load_step=200000"],
    "implicit": ["solver.scheme=implicit", "load.increment=20e3"],
    "implicit tight": ["solver.scheme=implicit", "load.increment=2e3", "solver.newton_tolerance=1e-10",
                       "solver.min_step_fraction=0.00390625", "ultimate.bracket=1e-4"],
}
answer = common.answer


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", nargs="+", default=["default", "0.2", "0.1"])
    ap.add_argument("--tight-all", action="store_true", help="the tight explicit run at 0.1 m too")
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "implicit"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    common.build()
    rows = []
    for m in a.meshes:
        # EVS by name: the documented tables were made with it
        sets = ["solver.evs=true", "output.particles=false", "output.grid=false"]
        if m != "default":
            os.makedirs(os.path.join(a.out, "meshes"), exist_ok=True)
            path = make_meshes.make("quad", float(m), os.path.join(a.out, "meshes"))
            sets.append(f"mesh.file={os.path.abspath(path)}")
        label = "default (0.5 m)" if m == "default" else f"{m} m Gmsh quads"
        found = {}
        for name, extra in RUNS.items():
            if name == "explicit tight" and m not in ("default", "0.2", "0.5") and not a.tight_all:
                continue
            r = common.run(f"{m}-{name.replace(' ', '-')}", a.out, None, sets + extra, threads=0)
            found[name] = r
            q, qt = r.get("qu_over_c"), r.get("qu_tangent_over_c")
            print(f"{label:18} {name:15} q_u/c {q or float('nan'):.4f} ({r.get('qu_definition')}; tangent "
                  f"{qt or float('nan'):.4f}) {r['wall']:7.2f} s", flush=True)
        for name, r in found.items():
            scheme = name.split()[0]
            tight = found.get(f"{scheme} tight")
            q, qt = answer(r), answer(tight) if tight else None
            phases = r.get("phase_seconds") or {}
            total = sum(phases.values()) or 1.0
            rows.append({
                "mesh": label, "run": name, **common.describe(r),
                "against_tight": f"{100 * (q / qt - 1):+.2f}%" if q and qt else "",
                "wall_s": f"{r['wall']:.2f}",
                "work": f"{r.get('newton_iterations', 0)} iterations" if scheme == "implicit"
                        else f"{r.get('time_steps', 0)} steps",
                "speedup": f"{found['explicit']['wall'] / r['wall']:.1f}" if name == "implicit" else "",
                **{f"{k}_share": f"{100 * v / total:.0f}%" for k, v in phases.items()},
                "status": r.get("failure", "ok"),
            })
    fields = ["mesh", "run", "name", "particles", "qu_over_c", "qu_high", "definition", "tangent_over_c",
              "against_tight", "wall_s", "work",
              "speedup", "stress_share", "assembly_share", "factorisation_share", "solve_share", "other_share", "status"]
    common.write_csv(os.path.join(a.out, "implicit.csv"), rows, fields)
    lines = ["| mesh | run | q_u/c | bracket to | ended by | tangent q_u/c | against tight | wall s | work | speed-up |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['mesh']} | {r['run']} | {r['qu_over_c'][:6]} | {r['qu_high'][:6]} | {r['definition']} | "
                     f"{r['tangent_over_c'][:6]} | {r['against_tight']} | {r['wall_s']} | {r['work']} | {r['speedup']} |")
    lines += ["", "Implicit time by phase (stress update with residuals, assembly, factorisation, solve, other):", ""]
    for r in rows:
        if r["run"].startswith("implicit"):
            shares = ", ".join(f"{k} {r.get(k + '_share', '')}" for k in
                               ("stress", "assembly", "factorisation", "solve", "other"))
            lines.append(f"- {r['mesh']}, {r['run']}: {shares}")
    text = "\n".join(lines) + "\n"
    open(os.path.join(a.out, "implicit.md"), "w").write(text)
    print()
    print(text)


if __name__ == "__main__":
    main()
