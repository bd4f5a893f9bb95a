#!/usr/bin/env python3
"""Mesh-refinement study of the strip footing: run time against error.

    python3 scripts/refine.py                          # 1.0 0.5 0.25 0.2 0.1 m, quads and triangles
    python3 scripts/refine.py --sizes 1.0 0.5 --jobs 2 # the short version CI runs
    python3 scripts/refine.py --no-evs --mode small --ppc 1 --cells tri
    python3 scripts/refine.py --mode small --weightless --scheme implicit --sizes 1.0 0.5 0.25 0.2 0.1 0.05 0.025 \
        --tri-sizes 1.0 0.5 0.25 0.2 0.1 0.05 --set load.increment=20e3 --tight --out results/refine-small
                                                       # the problem whose answer is pi + 2

The answer read is mpm's one q_u (src/solver/limit.rs): the limit load
with its bracket; the table has the benchmark's tangent q_u beside it.
--tight bisects the collapse to 1e-4 of the load (0.1% by default), for a
Richardson extrapolation that the bracket does not blur.

Meshes come from Gmsh (meshes/footing-*.geo at each size); each is run with
the default case (self-weight, then the footing load on the particles) and
the options given. Writes, in --out (default results/refine):
  refine.csv             cell size, type, ppc, particles, q_u/c, error against pi + 2,
                         wall time, time steps, particle-steps per second
  refine.png             error against wall time, log-log, a line per cell type
  load_displacement.png  every curve, with pi + 2
A case that fails is reported in the table and the plot; the study goes on.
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
    ap.add_argument("--sizes", type=float, nargs="+", default=[1.0, 0.5, 0.25, 0.2, 0.1])
    ap.add_argument("--cells", nargs="+", default=["quad", "tri"], choices=["quad", "tri"])
    ap.add_argument("--tri-sizes", type=float, nargs="+", default=None, help="sizes for triangles, if not --sizes")
    ap.add_argument("--ppc", type=int, default=4)
    ap.add_argument("--mode", default="large", choices=["large", "small"])
    ap.add_argument("--no-evs", action="store_true")
    ap.add_argument("--weightless", action="store_true", help="no self-weight (gravity.enabled = false)")
    ap.add_argument("--scheme", default=None, choices=["explicit", "implicit"])
    ap.add_argument("--tight", action="store_true", help="bracket the collapse to 1e-4 of the load")
    ap.add_argument("--set", action="append", default=[], help="more case overrides, key=value")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--compare", metavar="DIR", help="another study's folder (its refine.csv), drawn dashed in refine.png")
    ap.add_argument("--compare-label", default="explicit", help="the other study's name in the plot")
    ap.add_argument("--label", default=None, help="this study's name in the plot (default: the scheme)")
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "refine"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    common.build()
    mesh_dir = os.path.join(a.out, "meshes")
    os.makedirs(mesh_dir, exist_ok=True)
    specs, meta = [], []
    for cells in a.cells:
        for h in (a.tri_sizes if cells == "tri" and a.tri_sizes else a.sizes):
            name = f"{cells}-{h:g}"
            try:
                path = make_meshes.make(cells, h, mesh_dir)
            except Exception as e:  # a size Gmsh cannot mesh is a row, not a crash
                meta.append((cells, h, f"gmsh: {e}"))
                continue
            sets = [f"mesh.file={os.path.abspath(path)}", f"particles.per_cell={a.ppc}", f"solver.mode={a.mode}",
                    f"solver.evs={'false' if a.no_evs else 'true'}", "output.particles=false", "output.grid=false"]
            if a.weightless:
                sets.append("gravity.enabled=false")
            # explicit unless told: the studies' tables are
            sets.append(f"solver.scheme={a.scheme or 'explicit'}")
            if a.tight:
                sets += ["ultimate.bracket=1e-4", "solver.min_step_fraction=1e-4"]
            sets += a.set
            specs.append((name, a.out, None, sets))
            meta.append((cells, h, None))
    results = common.run_all(a.jobs, specs)
    rows, k = [], 0
    for cells, h, err in meta:
        if err:
            rows.append({"cell_size": h, "cell_type": cells, "ppc": a.ppc, "status": err})
            continue
        r = results[k]
        k += 1
        rows.append({"cell_size": h, "cell_type": cells, "ppc": a.ppc, **common.describe(r), **at_limit(r), "_run": r})
    fields = ["cell_size", "cell_type", "ppc", "name", "settlement_m", "footing_settlement_m", "loaded_width_m", "heave_m", "particles", "qu_over_c", "qu_high", "definition", "tangent_over_c", "error", "wall_s", "time_steps", "particle_steps_per_s", "status"]
    common.write_csv(os.path.join(a.out, "refine.csv"), rows, fields)
    plot_error(rows, os.path.join(a.out, "refine.png"), a)
    runs = [r["_run"] for r in rows if "_run" in r]
    weight = ", weightless" if a.weightless else ""
    common.plot_curves(runs, os.path.join(a.out, "load_displacement.png"),
                       f"mesh refinement ({scheme_of(a)}, {a.mode}{weight}, {a.ppc} per cell, EVS {'off' if a.no_evs else 'on'})")
    print(open(os.path.join(a.out, "refine.csv")).read())
    lines = []
    for cells in a.cells:
        ok = sorted(((float(r["cell_size"]), float(r["qu_over_c"])) for r in rows
                     if r["cell_type"] == cells and r.get("qu_over_c")), reverse=True)
        if len(ok) >= 3:
            lines.append(f"{cells}: " + richardson(ok[-3:]))
    if lines:
        text = "Richardson extrapolation from the three finest meshes:\n" + "\n".join(lines) + "\n"
        print(text)
        open(os.path.join(a.out, "richardson.txt"), "w").write(text)
    print("wrote", a.out)


def at_limit(r):
    """The state at q_u, from the run's table: the monitored and the mean
    settlement, the width the load acts over and the heave."""
    q = r.get("qu_kpa")
    path = os.path.join(r.get("out", ""), "load_displacement.csv")
    if not q or not os.path.exists(path):
        return {}
    import csv
    row = next((x for x in csv.DictReader(open(path)) if float(x["pressure_kpa"]) == q), None)
    if not row:
        return {}
    return {k: f"{float(row[k]):.5f}" for k in ("settlement_m", "footing_settlement_m", "loaded_width_m", "heave_m")
            if row.get(k)}


def richardson(three):
    """q_u(h -> 0) and the observed order p from (h, q) on three meshes,
    coarse to fine: q(h) = q0 + C h^p, solved for p by bisection (the ratios
    of the sizes need not be equal). Says so when the three are not in the
    asymptotic range (the differences change sign, or p falls outside 0.2-5)."""
    (h1, q1), (h2, q2), (h3, q3) = three
    d12, d23 = q1 - q2, q2 - q3
    where = f"h = {h1:g}, {h2:g}, {h3:g} m: q_u/c = {q1:.4f}, {q2:.4f}, {q3:.4f}"
    if d12 == 0 or d23 == 0 or (d12 > 0) != (d23 > 0):
        return f"{where}: not monotone, no extrapolation"
    f = lambda p: (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - d12 / d23
    lo, hi = 0.2, 5.0
    if f(lo) * f(hi) > 0:
        return f"{where}: the observed order is outside 0.2-5, no extrapolation"
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if f(lo) * f(mid) <= 0:
            hi = mid
        else:
            lo = mid
    p = 0.5 * (lo + hi)
    q0 = q3 - d23 * h3 ** p / (h2 ** p - h3 ** p)
    return f"{where}: observed order {p:.2f}, q_u/c(h -> 0) = {q0:.4f} ({100 * (q0 / common.PI2 - 1):+.3f}% against pi + 2)"


def scheme_of(a):
    return a.scheme or ("implicit" if "solver.scheme=implicit" in a.set else "explicit")


def plot_error(rows, path, a):
    import csv
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=110)
    label = a.label or scheme_of(a)
    if a.compare:
        other = list(csv.DictReader(open(os.path.join(a.compare, "refine.csv"))))
        for cells, marker in (("quad", "s"), ("tri", "^")):
            ok = [r for r in other if r["cell_type"] == cells and r.get("qu_over_c")]
            if ok:
                t = [float(r["wall_s"]) for r in ok]
                e = [abs(float(r["error"])) for r in ok]
                name = a.compare_label
                ax.loglog(t, e, marker=marker, ls="--", alpha=0.7, label=f"{cells}, {name}")
                for r, x, y in zip(ok, t, e):
                    ax.annotate(f"{float(r['cell_size']):g}", (x, y), textcoords="offset points", xytext=(4, -8), fontsize=6, alpha=0.7)
    for cells, marker in (("quad", "s"), ("tri", "^")):
        ok = [r for r in rows if r["cell_type"] == cells and r.get("qu_over_c")]
        if ok:
            t = [float(r["wall_s"]) for r in ok]
            e = [abs(float(r["error"])) for r in ok]
            ax.loglog(t, e, marker=marker, label=f"{cells}, {label}")
            for r, x, y in zip(ok, t, e):
                ax.annotate(f"{r['cell_size']:g} m", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        bad = [r for r in rows if r["cell_type"] == cells and not r.get("qu_over_c")]
        for r in bad:
            ax.annotate(f"{cells} {r['cell_size']:g} m failed", (0.02, 0.95 - 0.05 * bad.index(r)), xycoords="axes fraction", fontsize=7, color="red")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("|q_u/c − (π + 2)| / (π + 2)")
    ax.set_title(f"run time against error ({a.mode}, {a.ppc} per cell)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    main()
