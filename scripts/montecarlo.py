#!/usr/bin/env python3
"""Monte Carlo of the footing on random undrained strength, as tasks on Dask.

    python3 scripts/montecarlo.py default --n 200 --cov 0.5 --theta 1.0 --out results/mc
    python3 scripts/montecarlo.py CASE --n N --cov V --theta T [--seed S] [--scheduler tcp://HOST:8786] --out DIR

Each realisation k runs `mpm run CASE` with `[random_field]` on the case's
first Tresca material (lognormal c about its cohesion, COV V, scale of
fluctuation T in m or `inf`, Markov correlation) and seed S + k, implicit,
steps of 0.2 c up to 50 c (c the mean strength; the collapse is bisected
to 0.1% of the load, and the strongest realisations collapse too), no
frames. The realisations are Dask tasks: on a LocalCluster
of this machine's cores (one thread each) by default, or on the cluster at
--scheduler (started with `dask scheduler` and `dask worker ADDRESS`).

Writes DIR/montecarlo.csv, a row per realisation as it ends: seed,
qu_over_c (N_c = q_u / mean c, mpm's one q_u: src/solver/limit.rs),
settlement, newton_iterations, wall_s, status ("ok", or "ok; then: ..."
for a run that read its q_u and later stopped on an error, such as the
soil heaving off the mesh after the collapse). A failed run stays in the
table with its status, and is counted: the statistics over the others
would be biased towards the realisations that reached a collapse, so they
are printed with a warning, and summary.json holds `failed` and
`failed_seeds`. A rerun skips the
seeds the table has. Then prints the mean and COV of N_c with 95%
confidence intervals, writes them to DIR/summary.json, and draws
DIR/histogram.png and DIR/convergence.png.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

FIELDS = ["seed", "qu_over_c", "settlement_m", "newton_iterations", "wall_s", "status"]


def realise(mpm, case, sets, seed):
    """One realisation: a row of the table. Runs anywhere the binary and the case are."""
    with tempfile.TemporaryDirectory(prefix="mpm-mc-") as out:
        cmd = [mpm, "run", "-q"] + ([case] if case != "default" else [])
        for s in sets + [f"random_field.seed={seed}", "solver.threads=1"]:
            cmd += ["--set", s]
        cmd += ["--out", out]
        t = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t
        row = {"seed": seed, "qu_over_c": "", "settlement_m": "", "newton_iterations": "", "wall_s": f"{wall:.3f}"}
        path = os.path.join(out, "summary.json")
        if not os.path.exists(path):
            row["status"] = (r.stderr.strip().splitlines() or [f"exit {r.returncode}"])[-1]
            return row
        s = json.load(open(path))
        q = common.answer(s)
        row.update(settlement_m=s.get("settlement_m", ""), newton_iterations=s.get("newton_iterations", ""))
        if not q:
            row["status"] = (r.stderr.strip().splitlines() or ["no ultimate load reached"])[-1]
        else:
            # q_u comes from states in equilibrium before the run's end; a run
            # the soil then carried off the mesh still read it (the note says so)
            row["qu_over_c"] = f"{q:.6f}"
            row["status"] = "ok" if r.returncode == 0 else "ok; then: " + s["stop"].get("message", s["stop"]["reason"])
        return row


def tresca_material(case):
    """The group and cohesion of the case's first Tresca material."""
    cmd = [common.MPM, "run", "--print-case"] + ([case] if case != "default" else [])
    text = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    for m in tomllib.loads(text).get("materials", []):
        if m.get("model") == "tresca":
            return m["group"], float(m["cohesion"])
    sys.exit(f"{case}: no Tresca material to give a random strength")


def statistics(values):
    """Mean and COV of N_c with 95% intervals: the mean's from its standard
    error, the COV's from the normal approximation of its sampling error,
    sqrt((1 + 2 v^2) / (2 n)) v."""
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    cov = sd / mean
    se_mean = sd / math.sqrt(n)
    se_cov = cov * math.sqrt((1 + 2 * cov * cov) / (2 * n))
    return {"n": n, "mean_nc": mean, "cov_nc": cov,
            "mean_nc_ci95": [mean - 1.96 * se_mean, mean + 1.96 * se_mean],
            "cov_nc_ci95": [cov - 1.96 * se_cov, cov + 1.96 * se_cov]}


def plots(values, out, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def figure(name, xlabel, ylabel, draw):
        fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
        draw(ax)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=9)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(out, name))
        plt.close(fig)

    def histogram(ax):
        ax.hist(values, bins=max(5, int(math.sqrt(len(values)))), color="tab:blue", alpha=0.8)
        ax.axvline(common.PI2, color="k", ls="--", lw=1, label="π + 2")

    def running_mean(ax):
        means = [sum(values[:k]) / k for k in range(1, len(values) + 1)]
        ax.plot(range(1, len(values) + 1), means)
        ax.axhline(common.PI2, color="k", ls="--", lw=1, label="π + 2")

    figure("histogram.png", "N_c = q_u / mean c", "realisations", histogram)
    figure("convergence.png", "realisations", "running mean of N_c", running_mean)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", help="a case file, or `default`")
    ap.add_argument("--n", type=int, required=True, help="realisations")
    ap.add_argument("--cov", type=float, required=True, help="coefficient of variation of c")
    ap.add_argument("--theta", required=True, help="scale of fluctuation, m, or inf")
    ap.add_argument("--seed", type=int, default=1, help="the first realisation's seed")
    ap.add_argument("--scheduler", help="a Dask scheduler's address; default: a LocalCluster here")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster workers")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    theta = "inf" if a.theta.lower() in ("inf", "infinity") else f"{float(a.theta):g}"
    case = a.case if a.case == "default" else os.path.abspath(a.case)
    os.makedirs(a.out, exist_ok=True)
    common.build()
    group, cohesion = tresca_material(case)
    # loads up to 50 c: a strong realisation must reach its collapse too (the
    # case's own maximum would drop the strongest from the table, a bias);
    # the run ends at the collapse whatever the maximum
    sets = [f"random_field.group={group}", f"random_field.cov={a.cov}", f"load.max={50 * cohesion:g}",
            f"random_field.theta=[{theta}, {theta}]", "solver.scheme=implicit", f"load.increment={0.2 * cohesion:g}",
            "output.particles=false", "output.grid=false"]
    table = os.path.join(a.out, "montecarlo.csv")
    done = {}
    if os.path.exists(table):
        for r in csv.DictReader(open(table)):
            done[int(r["seed"])] = r
    seeds = [s for s in range(a.seed, a.seed + a.n) if s not in done]
    print(f"{len(done)} realisations in {table}, {len(seeds)} to run", flush=True)
    from dask.distributed import Client, LocalCluster, as_completed
    if a.scheduler:
        client, cluster = Client(a.scheduler), None
        # the realisations read q_u with common.answer: the workers need it
        client.upload_file(common.__file__)
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    start = time.perf_counter()
    try:
        new = not os.path.exists(table)
        with open(table, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=FIELDS)
            if new:
                w.writeheader()
            futures = [client.submit(realise, common.MPM, case, sets, s, key=f"mpm-{s}-{a.cov}-{theta}", pure=False)
                       for s in seeds]
            for k, fut in enumerate(as_completed(futures), 1):
                row = fut.result()
                w.writerow(row)
                f.flush()
                done[row["seed"]] = row
                bar = "#" * (30 * k // max(len(seeds), 1))
                line = f"[{bar:<30}] {k}/{len(seeds)}  {time.perf_counter() - start:.0f} s"
                if sys.stdout.isatty():
                    print("\r" + line, end="", flush=True)
                elif k == len(seeds) or k % max(len(seeds) // 10, 1) == 0:
                    print(line, flush=True)
        print()
    finally:
        client.close()
        if cluster:
            cluster.close()
    wall = time.perf_counter() - start
    rows = [done[s] for s in sorted(done) if a.seed <= s < a.seed + a.n]
    values = [float(r["qu_over_c"]) for r in rows if r["status"].startswith("ok") and r["qu_over_c"]]
    failed_seeds = [int(r["seed"]) for r in rows if not r["status"].startswith("ok")]
    failed = len(failed_seeds)
    if not values:
        sys.exit(f"no realisation reached an ultimate load ({failed} failed)")
    st = statistics(values)
    st.update(cov_c=a.cov, theta_m=theta, failed=failed, failed_seeds=failed_seeds, wall_s=wall, case=a.case,
              run_s_mean=sum(float(r["wall_s"]) for r in rows) / len(rows))
    json.dump(st, open(os.path.join(a.out, "summary.json"), "w"), indent=2)
    title = f"{a.case}: COV {a.cov}, θ = {theta} m, {st['n']} realisations"
    plots(values, a.out, title)
    print(f"mean N_c = {st['mean_nc']:.4f}  (95%: {st['mean_nc_ci95'][0]:.4f} to {st['mean_nc_ci95'][1]:.4f})")
    print(f"COV N_c  = {st['cov_nc']:.4f}  (95%: {st['cov_nc_ci95'][0]:.4f} to {st['cov_nc_ci95'][1]:.4f})")
    if failed:
        print(f"WARNING: {failed} of {len(rows)} realisations reached no collapse (seeds {failed_seeds[:10]}"
              f"{' ...' if failed > 10 else ''}): the statistics over the other {st['n']} leave them out, and are biased")
    print(f"{failed} failed; {wall:.1f} s wall for {len(seeds)} new runs; wrote {a.out}")


if __name__ == "__main__":
    common.ensure_venv()
    main()
