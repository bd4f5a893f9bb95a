#!/usr/bin/env python3
"""Every run of the paper's table, drawn as the paper draws it.

    python3 scripts/paper.py [--jobs 2] [--only fig3 fig4] [--out results]

Runs cases/footing-fig*.toml (and their variants: Fig. 3 with and without
EVS) and writes, in --out (default results/):
  paper.csv                   every run: q_u/c, error against pi + 2, wall time, steps
  fig3.png fig4.png fig6.png  load-displacement curves, q/c against settlement, with pi + 2
  fig9.png fig10.png          particles per cell; fig10 zooms on settlements of 0 to 0.15 m
  fig7-displacement.png       particles of the 0.5 m quad run (Fig. 6) at failure,
  fig8-eps_p.png              coloured by total displacement and by equivalent plastic
                              strain, rendered with pyvista off-screen from the VTU output
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()

CASES = os.path.join(common.ROOT, "cases")
OFF = ["output.particles=false", "output.grid=false"]

# figure -> [(run name, case file, overrides, legend)]
FIGURES = {
    "fig3": [
        ("fig3-0.5-evs", "footing-fig3-tri-0.5.toml", OFF, "0.5 m, EVS"),
        ("fig3-0.5-noevs", "footing-fig3-tri-0.5.toml", OFF + ["solver.evs=false"], "0.5 m, no EVS"),
        ("fig3-0.2-evs", "footing-fig3-tri-0.2.toml", OFF, "0.2 m, EVS"),
        ("fig3-0.2-noevs", "footing-fig3-tri-0.2.toml", OFF + ["solver.evs=false"], "0.2 m, no EVS"),
    ],
    "fig4": [
        ("fig4-small-particles", "footing-fig4-small-particles.toml", OFF, "small strain, load on particles"),
        ("fig4-small-nodes", "footing-fig4-small-nodes.toml", OFF, "small strain, load on nodes"),
        ("fig4-large-particles", "footing-fig4-large-particles.toml", OFF, "positions updated, load on particles"),
        ("fig4-large-nodes", "footing-fig4-large-nodes.toml", OFF, "positions updated, load on nodes"),
    ],
    "fig6": [
        ("fig6-quad-1.0", "footing-fig6-quad-1.0.toml", OFF, "regular 1.0 m quads"),
        ("fig6-quad-0.5", "footing-fig6-quad-0.5.toml", ["output.grid=false", "output.every=50"], "regular 0.5 m quads"),
        ("fig6-tri", "footing-fig6-tri.toml", OFF, "unstructured 0.5 m triangles"),
    ],
    "fig9": [
        ("fig9-ppc1", "footing-fig9-ppc1.toml", OFF, "1 particle per cell"),
        ("fig9-ppc4", "footing-fig9-ppc4.toml", OFF, "4 particles per cell"),
        ("fig9-ppc10", "footing-fig9-ppc10.toml", OFF, "10 particles per cell"),
    ],
}
# Settlement axes: small strain fails within centimetres
XMAX = {"fig3": 0.05, "fig4": 0.1}
TITLES = {
    "fig3": "Fig. 3: small strain, 1 particle per cell: EVS against locking",
    "fig4": "Fig. 4: load on particles or nodes; positions updated or not",
    "fig6": "Fig. 6: three meshes, 4 particles per cell, self-weight first",
    "fig9": "Fig. 9: regular 1.0 m triangles, particles per cell",
}


def render(run_dir, out_dir, title):
    """Fig. 7 and 8 from a run's particle frames: each particle a filled
    square of its own area, so that the field reads as continuous, with the
    footing and the original surface drawn. Fig. 7: the total displacement
    at the last frame; Fig. 8: the equivalent plastic strain gained over the
    last frames, near and after the collapse: the mechanism at work, Prandtl's
    wedge under the footing and the fan beside it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle
    import numpy as np
    import pyvista as pv
    reader = pv.get_reader(os.path.join(run_dir, "particles.pvd"))
    times = list(reader.time_values)
    frames = []
    for t in (times[max(0, len(times) - 3)], times[-1]):
        reader.set_active_time_value(t)
        frames.append(reader.read()[0])
    before, last = frames
    x = np.asarray(last.points)[:, :2]
    side = np.sqrt(np.asarray(last.point_data["volume"]))
    u = np.asarray(last.point_data["displacement"])
    fields = [
        ("fig7-displacement.png", np.sqrt((u ** 2).sum(axis=1)), "total displacement |u| (m)", (0, 5, 0, 6), "viridis"),
        ("fig8-eps_p.png", np.asarray(last.point_data["eps_p"]) - np.asarray(before.point_data["eps_p"]),
         f"equivalent plastic strain gained from q = {times[max(0, len(times) - 3)]:.0f} to {times[-1]:.0f} kPa",
         (0, 3.5, 2.5, 5.6), "magma_r"),
    ]
    for name, value, label, (x0, x1, y0, y1), cmap in fields:
        fig, ax = plt.subplots(figsize=(8, 6.2), dpi=120)
        keep = (x[:, 0] >= x0 - 0.2) & (x[:, 0] <= x1 + 0.2) & (x[:, 1] >= y0 - 0.2) & (x[:, 1] <= y1 + 0.2)
        squares = [Rectangle((px - s / 2, py - s / 2), s, s) for (px, py), s in zip(x[keep], side[keep])]
        pc = PatchCollection(squares, cmap=cmap, linewidths=0)
        pc.set_array(value[keep])
        ax.add_collection(pc)
        ax.plot([0, 5], [5, 5], "k--", lw=0.8, label="original surface")
        ax.plot([0, 1], [5, 5], color="tab:red", lw=4, solid_capstyle="butt", label="footing (b = 1 m)")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        fig.colorbar(pc, ax=ax, label=label, shrink=0.8)
        ax.legend(loc="lower right", fontsize=8)
        ax.set_title(f"{title}, at q = {times[-1]:.0f} kPa", fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, name))
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", nargs="+", choices=list(FIGURES), default=list(FIGURES))
    ap.add_argument("--skip", nargs="+", default=[], help="runs to leave out (fig3-0.2-evs ...)")
    ap.add_argument("--set", action="append", default=[], help="more overrides for every run, key=value")
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results"))
    ap.add_argument("--fine", action="store_true",
                    help="draw Fig. 7 and 8 from a 0.1 m quad run (about 5 minutes more) instead of Fig. 6's 0.5 m one")
    a = ap.parse_args()
    runs_dir = os.path.join(a.out, "runs")
    os.makedirs(runs_dir, exist_ok=True)
    common.build()
    specs, index = [], []
    for fig in a.only:
        for name, case, sets, legend in FIGURES[fig]:
            if name in a.skip:
                continue
            specs.append((name, runs_dir, os.path.join(CASES, case), sets + a.set))
            index.append((fig, name, case, legend))
    results = common.run_all(a.jobs, specs)
    rows = [{"figure": fig, "run": name, "case": case, **common.describe(r)} for (fig, name, case, _), r in zip(index, results)]
    common.write_csv(os.path.join(a.out, "paper.csv"), rows, ["figure", "run", "case", "particles", "qu_over_c", "qu_high", "definition", "tangent_over_c", "error", "wall_s", "time_steps", "particle_steps_per_s", "status", "name"])
    for fig in a.only:
        sel = [(r, legend) for (f, _, _, legend), r in zip(index, results) if f == fig]
        runs, labels = [r for r, _ in sel], [lab for _, lab in sel]
        common.plot_curves(runs, os.path.join(a.out, f"{fig}.png"), TITLES[fig], xmax=XMAX.get(fig), labels=labels)
        if fig == "fig9":
            common.plot_curves(runs, os.path.join(a.out, "fig10.png"), "Fig. 10: Fig. 9 for settlements of 0 to 0.15 m", xmax=0.15, labels=labels)
        if fig == "fig6" and not a.fine:
            run = next(r for r in runs if r["name"] == "fig6-quad-0.5")
            if os.path.exists(os.path.join(run["out"], "particles.pvd")):
                render(run["out"], a.out, "regular 0.5 m quads, 4 particles per cell")
    if a.fine:
        sets = ["solver.scheme=explicit", "mesh.block.h=0.1", "output.grid=false", "output.every=5", "stop.steps_after_collapse=10",
                "output.fields=[\"displacement\", \"eps_p\", \"volume\"]"] + a.set
        r = common.run_all(1, [("fig7-quad-0.1", runs_dir, None, sets)])[0]
        render(r["out"], a.out, "regular 0.1 m quads, 4 particles per cell")
    print(open(os.path.join(a.out, "paper.csv")).read())
    print("wrote", a.out)


if __name__ == "__main__":
    main()
