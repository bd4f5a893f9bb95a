#!/usr/bin/env python3
"""Arc-length against load control: one ultimate load whatever the step.

    python3 scripts/arc_length.py                 # 0.2 and 0.1 m Gmsh quads
    python3 scripts/arc_length.py --meshes 0.2    # one mesh

Per mesh, two problems:
- small strain, weightless (the problem whose answer is pi + 2): load
  control bisected to 1e-4 of the load (its bracket), against arc-length
  runs with first steps of 2 and 20 kPa read to 1e-3, 1e-4 and 1e-5
  (ultimate.bracket: the arc stops once a doubling of the settlement adds
  less to the pressure), and Newton to 1e-10: the arc's q_u is the
  highest pressure in equilibrium once the curve is flat;
- the default case (self-weight, large deformation): load control's turn
  and highest equilibrium after it, against the arc's turn and its peak
  (the arc goes over it; load control finds no equilibrium past it).

Prints a table with the wall times and writes arc_length.csv, arc_length.md
and arc_length.png (the curves) to --out (default results/arc-length).
One run at a time, two threads.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
import make_meshes  # noqa: E402

# EVS by name: the documented tables were made with it
QUIET = ["output.particles=false", "output.grid=false", "solver.scheme=implicit", "solver.evs=true"]
SMALL = ["solver.mode=small", "gravity.enabled=false"]
ARC = ["load.arc_length=true"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", nargs="+", default=["0.2", "0.1"])
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "arc-length"))
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    os.makedirs(os.path.join(out, "meshes"), exist_ok=True)
    common.build()
    rows, curves = [], []
    for m in a.meshes:
        mesh = os.path.abspath(make_meshes.make("quad", float(m), os.path.join(out, "meshes")))
        base = QUIET + [f"mesh.file={mesh}"]
        runs = [
            ("small", "load control, 20 kPa, bisected to 1e-4",
             SMALL + ["load.increment=20e3", "ultimate.bracket=1e-4", "solver.min_step_fraction=1e-4"]),
        ]
        for b in ["1e-3", "1e-4", "1e-5"]:
            for inc in ["2", "20"]:
                runs.append(("small", f"arc, first step {inc} kPa, read to {b}",
                             SMALL + ARC + [f"load.increment={inc}e3", f"ultimate.bracket={b}", "stop.max_settlement=1.0"]))
        runs.append(("small", "arc, 20 kPa, read to 1e-4, Newton to 1e-10",
                     SMALL + ARC + ["load.increment=20e3", "ultimate.bracket=1e-4", "stop.max_settlement=1.0",
                                    "solver.newton_tolerance=1e-10"]))
        runs += [
            ("large", "load control, 2 kPa", []),
            ("large", "arc, first step 2 kPa, stop 0.3 m", ARC + ["stop.max_settlement=0.3"]),
            ("large", "arc, first step 5 kPa, stop 0.3 m", ARC + ["load.increment=5e3", "stop.max_settlement=0.3"]),
            ("large", "arc, first step 20 kPa, stop 0.3 m", ARC + ["load.increment=20e3", "stop.max_settlement=0.3"]),
        ]
        for k, (problem, label, sets) in enumerate(runs):
            r = common.run(f"{m}-{k}", out, None, base + sets, threads=2)
            s, q = common.curve(r["out"])
            peak = max(q) if q else float("nan")
            after = (r.get("after_run_away") or {}).get("over_c")
            bracket = r.get("qu_bracket") or [None, None]
            row = {
                "mesh": f"{m} m quads", "problem": problem, "run": label,
                "qu_over_c": f"{common.answer(r) or float('nan'):.6f}",
                "bracket_to": f"{bracket[1]:.6f}" if bracket[1] else "",
                "definition": r.get("qu_definition", ""),
                "highest_over_c": f"{after if after else peak:.6f}",
                "end_over_c": f"{q[-1]:.6f}" if q else "",
                "steps": r.get("load_steps", ""), "newton_iterations": r.get("newton_iterations", ""),
                "wall_s": f"{r['wall']:.2f}", "stop": (r.get("stop") or {}).get("reason", r.get("failure")),
            }
            rows.append(row)
            curves.append((f"{m} m, {problem}: {label}", s, q))
            print(" | ".join(str(v) for v in row.values()), flush=True)
    fields = list(rows[0].keys())
    common.write_csv(os.path.join(out, "arc_length.csv"), rows, fields)
    lines = ["| " + " | ".join(fields) + " |", "|" + "---|" * len(fields)]
    lines += ["| " + " | ".join(str(r[k]) for k in fields) + " |" for r in rows]
    open(os.path.join(out, "arc_length.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(curves, os.path.join(out, "arc_length.png"))


def plot(curves, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for label, s, q in curves:
        ax = axes[0] if ", small:" in label else axes[1]
        style = "-" if "arc" in label else "o"
        ax.plot(s, q, style, ms=2.5, lw=1, label=label.split(": ", 1)[0].split(",")[0] + ": " + label.split(": ", 1)[1])
    for ax, title in zip(axes, ["small strain, weightless", "self-weight, large deformation"]):
        ax.axhline(common.PI2, color="k", lw=0.6, ls=":")
        ax.set_xlabel("settlement (m)")
        ax.set_ylabel("q / c")
        ax.set_title(title)
        ax.set_xscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
