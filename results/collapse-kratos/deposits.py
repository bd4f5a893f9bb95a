"""The deposits at rest of the two codes side by side, read the same way:
the reach of a share of the mass (each point's far edge, a point a square
of side sqrt(volume)), as (reach - d0)/d0.

    python3 deposits.py KRATOS_POINTS_CSV OURS_RUN_DIR [d0]
        # points-at-rest.csv of run.py; the last particles_*.vtu of mpm run
"""
import csv, glob, math, sys
import meshio

def reaches(points, d0, shares=(0.9, 0.95, 0.98, 0.99, 0.995, 1.0)):
    # as src/solver/dynamic.rs reads its reach: the first far edge at which
    # the mass summed in order reaches the share (ties by mass)
    edges = sorted((x + 0.5 * math.sqrt(v), m) for x, v, m in points)
    total = sum(m for _, m in edges)
    out, below, k = [], 0.0, 0
    for share in shares:
        while below < share * total and k < len(edges):
            below += edges[k][1]; k += 1
        out.append((edges[k - 1][0] - d0) / d0)
    return shares, out

points_csv, ours_dir = sys.argv[1], sys.argv[2]
d0 = float(sys.argv[3]) if len(sys.argv) > 3 else 0.1
with open(points_csv) as f:
    kratos = [(float(r["x"]), float(r["volume"]), float(r["mass"])) for r in csv.DictReader(f)]
m = meshio.read(sorted(glob.glob(f"{ours_dir}/particles_*.vtu"))[-1])
ours = list(zip(m.points[:, 0], m.point_data["volume"].ravel(), m.point_data["mass"].ravel()))
shares, k = reaches(kratos, d0)
_, o = reaches(ours, d0)
print("| share of the mass | " + " | ".join(f"{s:g}" for s in shares) + " |")
print("| --- |" + " --- |" * len(shares))
print("| Kratos | " + " | ".join(f"{v:.3f}" for v in k) + " |")
print("| ours | " + " | ".join(f"{v:.3f}" for v in o) + " |")
print("| apart | " + " | ".join(f"{(b - a) / a:+.1%}" for a, b in zip(k, o)) + " |")
