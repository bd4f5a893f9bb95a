#!/usr/bin/env python3
"""Probabilistic bearing capacity, in the form of Griffiths & Fenton (2001):
mean N_c = q_u / mean(c) against theta / B for each COV of c.

    python3 scripts/mc_study.py                       # COV 0.1 0.25 0.5 1, theta/B 0.5 1 2 4 8 inf, 100 each
    python3 scripts/mc_study.py --n 30 --covs 0.5     # a quick look

B is the footing's full width (2 m: the default case models half of it).
Each point is `scripts/montecarlo.py default --n N --cov V --theta (theta/B) B`
into DIR/cov-V-theta-T (so a rerun goes on where it stopped); writes
DIR/study.csv (cov, theta_over_b, n, mean_nc, its 95% interval, cov_nc,
failed) and DIR/study.png.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

B = 2.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--covs", type=float, nargs="+", default=[0.1, 0.25, 0.5, 1.0])
    ap.add_argument("--thetas", nargs="+", default=["0.5", "1", "2", "4", "8", "inf"], help="theta / B")
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--scheduler")
    ap.add_argument("--out", default=os.path.join(common.ROOT, "results", "montecarlo"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for cov in a.covs:
        for t in a.thetas:
            theta = "inf" if t == "inf" else f"{float(t) * B:g}"
            out = os.path.join(a.out, f"cov-{cov:g}-theta-{t}")
            cmd = [sys.executable, os.path.join(common.HERE, "montecarlo.py"), "default", "--n", str(a.n),
                   "--cov", str(cov), "--theta", theta, "--out", out]
            if a.scheduler:
                cmd += ["--scheduler", a.scheduler]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                print(r.stderr[-2000:])
                rows.append({"cov": cov, "theta_over_b": t, "status": "failed"})
                continue
            s = json.load(open(os.path.join(out, "summary.json")))
            rows.append({"cov": cov, "theta_over_b": t, "n": s["n"], "mean_nc": f"{s['mean_nc']:.4f}",
                         "mean_nc_lo": f"{s['mean_nc_ci95'][0]:.4f}", "mean_nc_hi": f"{s['mean_nc_ci95'][1]:.4f}",
                         "cov_nc": f"{s['cov_nc']:.4f}", "failed": s["failed"], "wall_s": f"{s['wall_s']:.1f}",
                         "status": "ok"})
            print(f"COV {cov:g}, theta/B {t}: mean N_c {s['mean_nc']:.3f} "
                  f"({s['mean_nc_ci95'][0]:.3f}-{s['mean_nc_ci95'][1]:.3f}), COV N_c {s['cov_nc']:.3f}, "
                  f"{s['wall_s']:.0f} s", flush=True)
    fields = ["cov", "theta_over_b", "n", "mean_nc", "mean_nc_lo", "mean_nc_hi", "cov_nc", "failed", "wall_s", "status"]
    common.write_csv(os.path.join(a.out, "study.csv"), rows, fields)
    plot(rows, a)


def plot(rows, a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=110)
    finite = [float(t) for t in a.thetas if t != "inf"]
    x_inf = (max(finite) if finite else 1.0) * 2.5
    for cov in a.covs:
        pts = [r for r in rows if r["cov"] == cov and r["status"] == "ok"]
        x = [x_inf if r["theta_over_b"] == "inf" else float(r["theta_over_b"]) for r in pts]
        y = [float(r["mean_nc"]) for r in pts]
        lo = [y[k] - float(r["mean_nc_lo"]) for k, r in enumerate(pts)]
        hi = [float(r["mean_nc_hi"]) - y[k] for k, r in enumerate(pts)]
        ax.errorbar(x, y, yerr=[lo, hi], marker="o", capsize=3, label=f"COV {cov:g}")
    ax.axhline(common.PI2, color="k", ls="--", lw=1, label="π + 2")
    ax.set_xscale("log")
    ticks = finite + [x_inf]
    ax.set_xticks(ticks)
    ax.set_xticklabels([f"{t:g}" for t in finite] + ["∞"])
    ax.set_xlabel("θ / B")
    ax.set_ylabel("mean N_c = mean q_u / mean c")
    ax.set_title(f"random undrained strength, default footing, {a.n} realisations a point", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "study.png"))
    plt.close(fig)


if __name__ == "__main__":
    common.ensure_venv()
    main()
