#!/usr/bin/env python3
"""Particle-density study of the strip footing (the paper's Fig. 9 and 10).

    python3 scripts/density.py                        # 1, 4, 9, 10, 16 per cell on the 1.0 m triangles
    python3 scripts/density.py --case cases/default.toml --ppc 1 4 --jobs 2

Runs one case (default: cases/footing-fig9-ppc4.toml, regular 1.0 m
triangles, large deformation, traction on the particles) at each number of
particles per cell. Writes, in --out (default results/density):
  density.csv             ppc, particles, q_u/c, error, wall time, time steps, particle-steps per second
  density.png             error against wall time
  load_displacement.png   every curve, with pi + 2 (Fig. 9)
  load_displacement_zoom.png  settlements of 0 to 0.15 m (Fig. 10)
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default=os.path.join(common.ROOT, "cases", "footing-fig9-ppc4.toml"))
    ap.add_argument("--ppc", type=int, nargs="+", default=[1, 4, 9, 10, 16])
    ap.add_argument("--set", action="append", default=[], help="more case overrides, key=value")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "density"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    common.build()
    specs = [(f"ppc-{n}", a.out, a.case, [f"particles.per_cell={n}", "output.particles=false", "output.grid=false"] + a.set) for n in a.ppc]
    results = common.run_all(a.jobs, specs)
    rows = [{"ppc": n, **common.describe(r)} for n, r in zip(a.ppc, results)]
    fields = ["ppc", "name", "particles", "qu_over_c", "qu_high", "definition", "tangent_over_c", "error", "wall_s", "time_steps", "particle_steps_per_s", "status"]
    common.write_csv(os.path.join(a.out, "density.csv"), rows, fields)
    labels = [f"{n} per cell" for n in a.ppc]
    common.plot_curves(results, os.path.join(a.out, "load_displacement.png"), "particles per cell (Fig. 9)", labels=labels)
    common.plot_curves(results, os.path.join(a.out, "load_displacement_zoom.png"), "particles per cell, settlements to 0.15 m (Fig. 10)", xmax=0.15, labels=labels)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=110)
    ok = [r for r in rows if r["qu_over_c"]]
    if ok:
        t = [float(r["wall_s"]) for r in ok]
        e = [abs(float(r["error"])) for r in ok]
        ax.loglog(t, e, marker="o")
        for r, x, y in zip(ok, t, e):
            ax.annotate(f"{r['ppc']} ppc", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    for k, r in enumerate(x for x in rows if not x["qu_over_c"]):
        ax.annotate(f"{r['ppc']} ppc failed: {r['status'][:60]}", (0.02, 0.95 - 0.05 * k), xycoords="axes fraction", fontsize=7, color="red")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("|q_u/c − (π + 2)| / (π + 2)")
    ax.set_title("particles per cell: run time against error")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "density.png"))
    print(open(os.path.join(a.out, "density.csv")).read())
    print("wrote", a.out)


if __name__ == "__main__":
    main()
