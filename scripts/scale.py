#!/usr/bin/env python3
"""The implicit scheme at scale: the default footing's whole 2 kPa curve on
Gmsh quads of 0.2, 0.1, 0.05 (and 0.025) m (mean dilatation, the default
on quads; --set solver.evs=true for EVS), and where each Newton
iteration's time goes.

    python3 scripts/scale.py                       # 0.2, 0.1 and 0.05 m
    python3 scripts/scale.py --meshes 0.2 0.1 0.05 0.025
    python3 scripts/scale.py --meshes 0.2 --check  # CI: q_u in its band
    python3 scripts/scale.py --meshes 0.05 --tight # and the tight run beside it

One run at a time, two threads. Per mesh: q_u/c and its bracket, the wall
time, load steps, Newton iterations, linear solves, LDLᵀ and LU
factorisations, GMRES iterations, and per Newton iteration the
milliseconds of the stress update, assembly, factorisation and solve,
beside one LDLᵀ's multiply-adds and the rate its factorisations ran at.
q_u is set against the tight answer on the same mesh (2 kPa steps, Newton
to 1e-10, bracketed to 0.01%: scripts/implicit.py's, made by the direct
LU before GMRES, at 0.2 and 0.1 m; --tight runs it here, for any mesh).
Writes scale.csv and scale.md to --out (default results/scale).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
import make_meshes  # noqa: E402

# the tight implicit answers of results/implicit/implicit.md (q_u/c, top of
# its bracket), made with the direct LU of the build before GMRES
TIGHT = {"0.2": 5.1800, "0.1": 5.1400}
# how far q_u may sit from the tight answer: the target of issue 27
BAND = 0.002
SETS = ["solver.scheme=implicit", "output.particles=false", "output.grid=false"]
TIGHT_SETS = ["solver.newton_tolerance=1e-10", "solver.min_step_fraction=0.00390625", "ultimate.bracket=1e-4"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--meshes", nargs="+", default=["0.2", "0.1", "0.05"])
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "scale"))
    ap.add_argument("--check", action="store_true", help="fail unless q_u is within 0.2%% of the tight answer")
    ap.add_argument("--tight", action="store_true", help="run the tight answer too, on every mesh")
    ap.add_argument("--set", action="append", default=[], help="more case overrides, key=value "
                    "(e.g. solver.evs=true: the paper's treatment, not the default case's); the tight runs take them too")
    a = ap.parse_args()
    out = os.path.abspath(a.out)
    os.makedirs(os.path.join(out, "meshes"), exist_ok=True)
    common.build()
    rows, bad = [], []
    for m in a.meshes:
        path = make_meshes.make("quad", float(m), os.path.join(out, "meshes"))
        r = common.run(f"quad-{m}", out, None, SETS + a.set + [f"mesh.file={os.path.abspath(path)}"], threads=2)
        q = common.answer(r)
        lin = r.get("linear_solver") or {}
        ph = r.get("phase_seconds") or {}
        its = max(r.get("newton_iterations", 0), 1)
        factors = lin.get("ldlt_factorisations", 0)
        # the factorisation time holds faer's LU where LDLT failed: no rate then
        rate = (2 * lin.get("ldlt_multiply_adds", 0) * factors / ph["factorisation"] / 1e9
                if ph.get("factorisation") and not lin.get("lu_factorisations") else float("nan"))
        tight = TIGHT.get(m)
        if a.tight:
            t = common.run(f"quad-{m}-tight", out, None,
                           SETS + TIGHT_SETS + a.set + [f"mesh.file={os.path.abspath(path)}"], threads=2)
            tight = common.answer(t)
            print(f"{m} m quads, tight: q_u/c {tight} in {t['wall']:.1f} s, {t.get('newton_iterations')} iterations",
                  flush=True)
        against = q / tight - 1 if q and tight else None
        row = {
            "mesh": f"{m} m quads", "particles": r.get("particles", ""),
            "qu_over_c": f"{q:.4f}" if q else "",
            "bracket_to": f"{(r.get('qu_bracket') or [None, None])[1] or float('nan'):.4f}",
            "against_tight": f"{100 * against:+.3f}%" if against is not None else "",
            "wall_s": f"{r['wall']:.2f}", "load_steps": r.get("load_steps", ""),
            "newton_iterations": r.get("newton_iterations", ""),
            "solves": lin.get("linear_solves", ""), "ldlt": factors, "lu": lin.get("lu_factorisations", ""),
            "gmres_iterations": lin.get("krylov_iterations", ""),
            **{f"{k}_ms_per_iteration": f"{1e3 * ph.get(k, 0) / its:.2f}"
               for k in ("stress", "assembly", "factorisation", "solve", "other")},
            "ms_per_iteration": f"{1e3 * sum(ph.values()) / its:.2f}",
            "ldlt_multiply_adds": f"{lin.get('ldlt_multiply_adds', 0):.3g}",
            "factor_gflops": f"{rate:.1f}",
            "status": r.get("failure", "ok"),
        }
        rows.append(row)
        print(f"{row['mesh']:14} q_u/c {row['qu_over_c']} (to {row['bracket_to']}, {row['against_tight'] or 'no tight answer'}) "
              f"{row['wall_s']} s, {row['newton_iterations']} iterations, {row['ms_per_iteration']} ms each "
              f"(factorisation {row['factorisation_ms_per_iteration']}, solve {row['solve_ms_per_iteration']}), "
              f"{factors} LDLT of {row['ldlt_multiply_adds']} multiply-adds at {row['factor_gflops']} GFlop/s, "
              f"{row['gmres_iterations']} GMRES iterations, {row['status']}", flush=True)
        if r.get("failure") or (against is not None and abs(against) > BAND):
            bad.append(m)
    fields = list(rows[0].keys())
    common.write_csv(os.path.join(out, "scale.csv"), rows, fields)
    head = ["mesh", "particles", "qu_over_c", "against_tight", "wall_s", "newton_iterations", "ldlt",
            "gmres_iterations", "ms_per_iteration", "factorisation_ms_per_iteration", "solve_ms_per_iteration",
            "factor_gflops"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(r[k]) for k in head) + " |" for r in rows]
    open(os.path.join(out, "scale.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    if a.check and bad:
        sys.exit(f"scale.py: q_u outside {100 * BAND}% of the tight answer, or no answer, on {bad}")


if __name__ == "__main__":
    main()
