#!/usr/bin/env python3
"""Import and VTU-write speed on a 1e6-cell mesh (pip install gmsh).

    python3 scripts/bench_io.py [--h 0.005]

Meshes the 5 x 5 m benchmark block with regular quads of size h (1e6 cells
at h = 0.005) in MSH 4.1 binary and ASCII and 2.2 binary, times `mpm mesh`
on each, then `mpm seed --ppc 4 -o` (1e6 particles at h = 0.01).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_meshes  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
MPM = os.path.join(ROOT, "target", "release", "mpm")


def timed(cmd):
    t = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return time.perf_counter() - t, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--h", type=float, default=0.005)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    tmp = tempfile.mkdtemp()
    for version, binary in (("4.1", True), ("4.1", False), ("2.2", True)):
        d = os.path.join(tmp, f"{version}-{binary}")
        os.makedirs(d)
        path = make_meshes.make("quad", a.h, d, version, binary)
        wall, out = timed([MPM, "mesh", path])
        read = float(re.search(r"read in ([0-9.]+) s", out).group(1))
        cells = int(re.search(r"cells (\d+)", out).group(1))
        size = os.path.getsize(path) / 1e6
        kind = "binary" if binary else "ASCII"
        print(f"import MSH {version} {kind}: {cells} cells, {size:.0f} MB, read + checks {read:.2f} s ({cells / read / 1e6:.2f} M cells/s), whole command {wall:.2f} s")
    d = os.path.join(tmp, "seed")
    os.makedirs(d)
    path = make_meshes.make("quad", 2 * a.h, d, "4.1", True)
    out_vtu = os.path.join(d, "particles.vtu")
    wall, out = timed([MPM, "seed", path, "--ppc", "4", "-o", out_vtu])
    print("seed:", out.strip().replace("\n", "; "))


if __name__ == "__main__":
    main()
