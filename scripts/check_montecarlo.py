#!/usr/bin/env python3
"""CI's check of scripts/montecarlo.py on Dask's own scheduler and workers:

- 6 realisations on a LocalCluster of 2 workers; a rerun with --n 8 runs
  only the 2 new seeds;
- the same 8 seeds on a `dask scheduler` and two `dask worker` processes
  started here: the same table, seed by seed, bit for bit;
- COV 0: every realisation is the deterministic footing, COV of N_c 0;
- theta infinite: mean N_c the deterministic one, COV of q_u that of c.

    python3 scripts/check_montecarlo.py [--out DIR]
"""
import argparse
import csv
import json
import os
import shutil
import socket
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.ensure_venv()
HERE = os.path.dirname(os.path.abspath(__file__))
PY = sys.executable
FAILED = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        FAILED.append(what)


def mc(out, *args):
    cmd = [PY, os.path.join(HERE, "montecarlo.py"), "default", "--cov", "0.4", "--theta", "1.0", "--out", out, *args]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout, r.stderr)
    return r


def table(out):
    return {r["seed"]: r for r in csv.DictReader(open(os.path.join(out, "montecarlo.csv")))}


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(common.ROOT, "target", "check-montecarlo"))
    a = ap.parse_args()
    shutil.rmtree(a.out, ignore_errors=True)
    local, remote, zero = (os.path.join(a.out, d) for d in ("local", "scheduler", "cov0"))
    r = mc(local, "--n", "6", "--workers", "2")
    check(r.returncode == 0 and len(table(local)) == 6, "6 realisations on a LocalCluster of 2 workers")
    r = mc(local, "--n", "8", "--workers", "2")
    check(r.returncode == 0 and "6 realisations in" in r.stdout and "2 to run" in r.stdout and len(table(local)) == 8,
          "a rerun with --n 8 runs only the 2 new seeds")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    bin_dir = os.path.dirname(PY)
    sched = subprocess.Popen([os.path.join(bin_dir, "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                              "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = []
    try:
        time.sleep(3)
        for _ in range(2):
            workers.append(subprocess.Popen([os.path.join(bin_dir, "dask"), "worker", address, "--nthreads", "1",
                                             "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        time.sleep(3)
        r = mc(remote, "--n", "8", "--scheduler", address)
        check(r.returncode == 0, f"8 realisations on `dask scheduler` at {address} and two `dask worker`s")
    finally:
        for p in workers + [sched]:
            p.terminate()
        for p in workers + [sched]:
            p.wait(timeout=30)
    a_rows, b_rows = table(local), table(remote)
    same = sorted(a_rows) == sorted(b_rows) and all(
        a_rows[s]["qu_over_c"] == b_rows[s]["qu_over_c"] and a_rows[s]["settlement_m"] == b_rows[s]["settlement_m"]
        for s in a_rows)
    check(same, "the same q_u/c and settlement for every seed, local and on the scheduler")
    check(all(r["status"].startswith("ok") for r in a_rows.values()), "every realisation reached an ultimate load")
    s = json.load(open(os.path.join(remote, "summary.json")))
    check(all(k in s for k in ("mean_nc", "cov_nc", "mean_nc_ci95")), "summary.json has mean_nc, cov_nc and the interval")
    for png in ("histogram.png", "convergence.png"):
        d = open(os.path.join(remote, png), "rb").read()
        check(d[:8] == b"\x89PNG\r\n\x1a\n" and len(d) > 1000, f"{png} written")
    cmd = [PY, os.path.join(HERE, "montecarlo.py"), "default", "--cov", "0", "--theta", "1.0", "--n", "3",
           "--workers", "2", "--out", zero]
    r = subprocess.run(cmd, capture_output=True, text=True)
    z = json.load(open(os.path.join(zero, "summary.json"))) if r.returncode == 0 else {}
    det = subprocess.run([common.MPM, "run", "-q", "--set", "solver.scheme=implicit", "--set", "load.increment=20e3",
                          "--set", "output.particles=false", "--set", "output.grid=false", "--out",
                          os.path.join(a.out, "deterministic")], capture_output=True, text=True)
    d = json.load(open(os.path.join(a.out, "deterministic", "summary.json")))
    check(r.returncode == 0 and abs(z.get("mean_nc", 0) - d["qu_over_c"]) < 1e-6 and z.get("cov_nc") == 0.0,
          f"COV 0: mean N_c {z.get('mean_nc')} is the deterministic {d['qu_over_c']}, COV {z.get('cov_nc')}")
    # theta infinite: each realisation uniform, q_u = N_c c_p, so the mean
    # N_c is the deterministic one and the COV of q_u is that of c, within
    # three standard errors of 60 realisations
    inf = os.path.join(a.out, "inf")
    cmd = [PY, os.path.join(HERE, "montecarlo.py"), "default", "--cov", "0.3", "--theta", "inf", "--n", "60",
           "--workers", "2", "--out", inf]
    r = subprocess.run(cmd, capture_output=True, text=True)
    s = json.load(open(os.path.join(inf, "summary.json"))) if r.returncode == 0 else {}
    n, v = s.get("n", 0), 0.3
    se_mean = v * d["qu_over_c"] / max(n, 1) ** 0.5
    se_cov = v * ((1 + 2 * v * v) / (2 * max(n, 1))) ** 0.5
    check(n == 60 and s.get("failed") == 0 and abs(s["mean_nc"] - d["qu_over_c"]) < 3 * se_mean
          and abs(s["cov_nc"] - v) < 3 * se_cov,
          f"theta inf: mean N_c {s.get('mean_nc')} against {d['qu_over_c']} (se {se_mean:.3f}), "
          f"COV {s.get('cov_nc')} against {v} (se {se_cov:.3f}), {s.get('failed')} failed")
    print(f"{len(FAILED)} montecarlo checks failed")
    sys.exit(1 if FAILED else 0)


if __name__ == "__main__":
    main()
