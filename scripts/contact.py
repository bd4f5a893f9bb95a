#!/usr/bin/env python3
"""Soil-structure benchmarks with rigid bodies in contact (issue 14):

- a rigid strip footing pushed into Tresca clay, smooth and rough (adhesion
  c), on Gmsh's 0.2 m quads graded to 0.05 m at the footing's edge, and
  0.2 m triangles graded to 0.025 m (and the smooth one on 0.2 m quads
  throughout): q_u/c from the plateau of the reaction against pi + 2;
- a smooth rigid wall moved away from and into Tresca soil: the thrust
  against Rankine's active (tension cut off) and passive thrusts; and one
  turned about its toe, against the same and the translating wall's;
- a rigid footing on the whole domain under a load at e = 0, B/12 and B/6,
  free to turn: q_u/c against Meyerhof's (pi + 2)(1 - 2e/B), and against
  the centred run on the same mesh.

    python3 scripts/contact.py                 # all, 2 at a time (35 minutes)
    python3 scripts/contact.py --only wall     # the walls alone
    python3 scripts/contact.py --band wall-active:87.3:88.2   # exit 1 outside
    python3 scripts/contact.py --implicit      # the footings and walls under Newton, against the explicit table
    python3 scripts/contact.py --penetration   # the rough footing to a settlement of B
    python3 scripts/contact.py --penetration --per-cell 16   # its particle density

Prints a table and writes results/contact/contact.{csv,md} and a plot of
the footing curves. The incline and the elastic footing are tests
(tests/contact.rs, tests/fem.rs).
"""
import argparse
import csv
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()

OUT = os.path.join(common.ROOT, "results", "contact")
CASES = os.path.join(common.ROOT, "cases")
TRI = "mesh.file=" + os.path.join(common.ROOT, "meshes", "footing-body-graded-tri-0.2-0.025.msh")
UNIFORM = "mesh.file=" + os.path.join(common.ROOT, "meshes", "footing-body-quad-0.2.msh")
# the same with 4 m of air (the mesh following the footing moves its air
# down) and the footing 2.4 m thick: on the 0.4 m one the soil beside it
# flowed over its top past 1 m
TALL = "mesh.file=" + os.path.join(common.ROOT, "meshes", "footing-body-tall-quad-0.2-4-t2.4.msh")

SPECS = [
    ("footing-smooth-quad", "footing-rigid-smooth.toml", []),
    ("footing-rough-quad", "footing-rigid-rough.toml", []),
    ("footing-smooth-tri", "footing-rigid-smooth.toml", [TRI]),
    ("footing-rough-tri", "footing-rigid-rough.toml", [TRI]),
    ("footing-smooth-uniform-quad", "footing-rigid-smooth.toml", [UNIFORM]),
    ("wall-active", "wall-active.toml", []),
    ("wall-passive", "wall-passive.toml", []),
    ("wall-active-rotating", "wall-active-rotating.toml", []),
    ("eccentric-0", "footing-rigid-eccentric.toml", ["bodies.0.eccentricity=0.0"]),
    ("eccentric-b12", "footing-rigid-eccentric.toml", [f"bodies.0.eccentricity={2 / 12!r}"]),
    ("eccentric-b6", "footing-rigid-eccentric.toml", [f"bodies.0.eccentricity={2 / 6!r}"]),
]
# Meyerhof's effective width B' = B - 2e: q_u / c = (pi + 2) (1 - 2e / B)
# over the whole B = 2 m
MEYERHOF = {"eccentric-0": 1.0, "eccentric-b12": 1 - 2 / 12, "eccentric-b6": 1 - 2 / 6}
# what runs under Newton: all but the wall turned about its toe, which
# finds no equilibrium past 6.6 mm where its soil cracks (docs/contact.md)
IMPLICIT = [n for n, _, _ in SPECS if n != "wall-active-rotating"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="*", help="runs whose names start so (footing, wall, footing-smooth-quad, ...)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--penetration", action="store_true",
                    help="push the rough footing (0.2 m quads, 9 particles a cell, the mesh following it) down 2 m = B in 10 mm steps, and draw the heave")
    ap.add_argument("--per-cell", type=int, default=9, help="the penetration's particles a cell (a square number)")
    ap.add_argument("--draw", action="store_true", help="the penetration: draw and tabulate the run in --out, not run it")
    ap.add_argument("--band", action="append", default=[], help="run:lo:hi, the value's band (exit 1 outside)")
    ap.add_argument("--implicit", action="store_true",
                    help="the runs the implicit scheme takes, under Newton, beside results/contact/contact.csv's explicit ones")
    ap.add_argument("--vs-explicit", type=float, help="with --implicit: exit 1 where a value is further than this %% from the explicit one")
    ap.add_argument("--out")
    a = ap.parse_args()
    a.out = a.out or (OUT + "-implicit" if a.implicit else OUT)
    common.build()
    if a.penetration:
        return penetration(a.out, a.per_cell, a.draw)
    chosen = [(n, c, s) for n, c, s in SPECS if not a.only or any(n.startswith(o) for o in a.only)]
    if a.implicit:
        chosen = [(n, c, s + ['solver.scheme="implicit"']) for n, c, s in chosen if n in IMPLICIT]
    else:
        chosen = [(n, c, s + ['solver.scheme="explicit"']) for n, c, s in chosen]
    specs = [(n, a.out, os.path.join(CASES, c), s) for n, c, s in chosen]
    results = common.run_all(a.jobs, specs)
    rows = []
    for (name, _, _, _), r in zip(specs, results):
        if "wall" in name:
            value, ref = r.get("thrust_kn_per_m"), r.get("rankine_kn_per_m")
            what = "thrust kN/m"
        else:
            value, ref = r.get("qu_over_c"), common.PI2 * MEYERHOF.get(name, 1.0)
            what = "q_u/c"
        err = 100 * (value / ref - 1) if value and ref else float("nan")
        rows.append({"run": name, "measure": what, "value": value, "reference": ref,
                     "error_percent": err, "cells": r.get("cells"), "particles": r.get("particles"),
                     "wall_s": r["wall"]})
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "contact.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = ["| run | measure | value | reference | error | cells | wall s |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        v = f"{r['value']:.3f}" if r["value"] else "not reached"
        lines.append(f"| {r['run']} | {r['measure']} | {v} | {r['reference']:.3f} | {r['error_percent']:+.2f}% "
                     f"| {r['cells']} | {r['wall_s']:.1f} |")
    text = "\n".join(lines)
    print(text)
    with open(os.path.join(a.out, "contact.md"), "w") as f:
        f.write(text + "\n")
    bad = []
    for b in a.band:
        name, lo, hi = b.split(":")
        v = next((r["value"] for r in rows if r["run"] == name), None)
        if v is None or not float(lo) <= v <= float(hi):
            bad.append(f"{name}: {v} outside [{lo}, {hi}]")
    if a.implicit:
        bad += against_explicit(rows, a.out, a.vs_explicit)
    for m in bad:
        print("FAILED", m)
    # the eccentric footings against the centred one on the same mesh: the
    # mesh's error cancels, Meyerhof's rule is left
    q0 = next((r["value"] for r in rows if r["run"] == "eccentric-0"), None)
    for r in rows:
        if q0 and r["run"] in MEYERHOF and r["run"] != "eccentric-0" and r["value"]:
            ratio = r["value"] / q0
            print(f"{r['run']}: q_u(e) / q_u(0) = {ratio:.4f} against Meyerhof's {MEYERHOF[r['run']]:.4f} "
                  f"({100 * (ratio / MEYERHOF[r['run']] - 1):+.2f}%)")
    feet = [r for (n, _, _, _), r in zip(specs, results) if n.startswith("footing")]
    if feet:
        common.plot_curves(feet, os.path.join(a.out, "footing.png"), "rigid footing in contact, 0.2 m cells graded at the edge",
                           xmax=0.02)
    sys.exit(1 if bad else 0)


def against_explicit(rows, out_dir, tolerance):
    """The implicit rows beside the explicit table's (results/contact/contact.csv,
    the same cases run by this script without --implicit): the difference and
    the speed-up, as a table in out_dir/against-explicit.md; the rows further
    apart than `tolerance` percent."""
    explicit = {r["run"]: r for r in csv.DictReader(open(os.path.join(OUT, "contact.csv")))}
    lines = ["| run | measure | implicit | explicit | difference | implicit s | explicit s | speed-up |",
             "|---|---|---|---|---|---|---|---|"]
    bad = []
    for r in rows:
        e = explicit[r["run"]]
        ev, es = float(e["value"]), float(e["wall_s"])
        diff = 100 * (r["value"] / ev - 1) if r["value"] else float("nan")
        lines.append(f"| {r['run']} | {r['measure']} | {r['value'] or float('nan'):.3f} | {ev:.3f} | {diff:+.2f}% "
                     f"| {r['wall_s']:.2f} | {es:.1f} | {es / r['wall_s']:.0f}x |")
        if tolerance is not None and not abs(diff) <= tolerance:
            bad.append(f"{r['run']}: implicit {r['value']} is {diff:+.2f}% from explicit {ev}")
    text = "\n".join(lines)
    print(text)
    with open(os.path.join(out_dir, "against-explicit.md"), "w") as f:
        f.write(text + "\n")
    return bad


def penetration(out_dir, per_cell=9, draw=False):
    """The rough rigid footing (adhesion c, bonded) pushed down to a settlement of
    B = 2 m in large deformation, 2.4 m thick, on the regular 0.2 m quads (4 m of air)
    with 9 particles a cell (or `per_cell`) and the mesh following the
    footing: its reaction curve against pi + 2 + gamma d / c, by stretch of
    settlement, and the particles at four settlements coloured by their
    displacement (the heave)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import meshio
    import numpy as np
    tag = "" if per_cell == 9 else f"-ppc{per_cell}"
    out = os.path.join(out_dir, "penetration-rough" + tag)

    def drawn(*_, **__):
        s = json.load(open(os.path.join(out, "summary.json")))
        return dict(s, wall=s["wall_seconds"])

    run = drawn if draw else common.run
    r = run("penetration-rough" + tag, out_dir, os.path.join(CASES, "footing-rigid-rough.toml"),
            # explicit: the mesh follows the footing in that scheme only
            [TALL, 'solver.scheme="explicit"', "solver.mode=large", "displacement.increment=0.01", "displacement.max=2.0",
             # 4 particles a cell swing twice as far as 9 as they cross cells
             f"particles.per_cell={per_cell}", "bodies.0.moving_mesh=true",
             # undrained: suction holds the soil to the base (separating, the
             # soil left behind by each step's overshoot stopped it at 1.44 m)
             "bodies.0.separation=false",
             # past 1.5 m a step's force error stalls near 2%
             "solver.force_tolerance=0.02", "solver.max_steps_per_load_step=100000",
             "output.every=50"], threads=0)
    s, q = common.curve(out)
    print(f"penetration: {len(s)} steps to {s[-1] if s else 0:.2f} m in {r['wall']:.0f} s; "
          f"plateau q_u/c = {r.get('qu_over_c')}; stopped: {r.get('stop', {}).get('reason')}")
    # against pi + 2 + gamma d / c (the trench stays open), by stretch
    import tomllib
    with open(os.path.join(CASES, "footing-rigid-rough.toml"), "rb") as f:
        soil = tomllib.load(f)["materials"][0]
    gamma_c = soil["density"] * 9.81 / soil["cohesion"]
    print("| settlement | mean q/c | / (pi+2+gamma d/c) | lowest | highest |")
    print("|---|---|---|---|---|")
    for lo, hi in ((0, 0.3), (0.3, 1.0), (1.0, 1.5), (1.5, 2.0)):
        band = [(v, v / (common.PI2 + gamma_c * d)) for d, v in zip(s, q) if lo < d <= hi + 1e-9]
        if band:
            mean = sum(v for v, _ in band) / len(band)
            ratios = [x for _, x in band]
            print(f"| {lo}-{hi} m | {mean:.3f} | {sum(ratios) / len(ratios):.3f} | {min(ratios):.3f} | {max(ratios):.3f} |")
    # every particle density run into out_dir, 9 a cell first
    runs = sorted((n for n in os.listdir(out_dir) if n.startswith("penetration-rough")), key=lambda n: (n != "penetration-rough", n))
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    for n in runs:
        d, v = common.curve(os.path.join(out_dir, n))
        ppc = n.split("-ppc")[1] if "-ppc" in n else "9"
        ax.plot([0] + d, [0] + v, lw=1.2, label=f"rigid rough footing (bonded, 2.4 m thick), 0.2 m quads, {ppc} particles a cell, moving mesh")
    ax.axhline(common.PI2, color="k", ls="--", lw=1, label="π + 2")
    ax.plot([0] + s, [common.PI2 + gamma_c * d for d in [0] + s], color="k", ls=":", lw=1,
            label="π + 2 + γd/c (the trench open)")
    ax.set_xlabel("settlement of the footing (m)")
    ax.set_ylabel("q / c")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "penetration.png"))
    plt.close(fig)
    frames = sorted(f for f in os.listdir(out) if f.startswith("particles_") and f.endswith(".vtu"))
    # the gap under the base: from the footing's lowest particles to the
    # soil's highest under them, in 0.1 m strips to x = 0.8 m
    for f in frames[1:]:
        x = meshio.read(os.path.join(out, f)).points
        body = meshio.read(os.path.join(out, f.replace("particles_", "bodies_"))).points[:, 1]
        base, top = body.min(), body.max()
        gaps = [base - x[(x[:, 0] >= a) & (x[:, 0] < a + 0.1) & (x[:, 1] < base), 1].max()
                for a in np.arange(0.0, 0.8, 0.1)]
        side = x[(x[:, 0] > 1.0) & (x[:, 0] < 1.1), 1].max() - base
        over = int(((x[:, 0] < 1.0) & (x[:, 1] > top)).sum())
        print(f"{f}: the footing's lowest particles at {base:.3f} m; the gap under them "
              f"{np.mean(gaps):.3f} m on average, {np.max(gaps):.3f} at most; the soil along its side "
              f"{side:.2f} m up; {over} soil particles over its top")
    picks = frames[1:][:: max(1, len(frames[1:]) // 4)][:4]
    fig, axes = plt.subplots(1, len(picks), figsize=(4 * len(picks), 4.2), dpi=110, squeeze=False)
    for ax, f in zip(axes[0], picks):
        p = meshio.read(os.path.join(out, f))
        b = meshio.read(os.path.join(out, f.replace("particles_", "bodies_")))
        u = np.linalg.norm(p.point_data["displacement"][:, :2], axis=1)
        sc = ax.scatter(p.points[:, 0], p.points[:, 1], c=u, s=2, cmap="viridis", vmin=0, vmax=0.5)
        ax.scatter(b.points[:, 0], b.points[:, 1], c="k", s=4)
        settle = -b.point_data["displacement"][0, 1]
        ax.set_title(f"settlement {settle:.2f} m", fontsize=9)
        ax.set_xlim(0, 3)
        ax.set_ylim(2.5, 7.6)
        ax.set_aspect("equal")
    fig.colorbar(sc, ax=axes[0].tolist(), label="|u| (m)", shrink=0.8)
    fig.savefig(os.path.join(out_dir, f"heave{tag}.png"))
    plt.close(fig)


if __name__ == "__main__":
    main()
