"""Run a case of make_case.py in Kratos MPM and read it as scripts/collapse.py
reads ours (src/solver/dynamic.rs, Gauge::measure): a point is a square of
side sqrt(volume); the front is the reach with no gap wider than a point,
the reach that of 99.5% of the mass, the height the top of the points
within a point's width of the wall. Prints a row every `every` steps and
stops, as ours does, when the kinetic energy has fallen below 1% of its
peak after the peak, and writes the points at rest to
CASE_DIR/points-at-rest.csv (x, y, volume, mass).

    KRATOS_PYTHON run.py CASE_DIR [every]
"""
import math, sys
import KratosMultiphysics as KM
import KratosMultiphysics.MPMApplication as MPM
from KratosMultiphysics.MPMApplication.mpm_analysis import MpmAnalysis

out = sys.argv[1]
every = int(sys.argv[2]) if len(sys.argv) > 2 else 10
params = KM.Parameters(open(f"{out}/ProjectParameters.json").read())
model = KM.Model()


def gauge(mp):
    pi = mp.ProcessInfo
    pts = []
    for e in mp.Elements:
        x = e.CalculateOnIntegrationPoints(MPM.MP_COORD, pi)[0]
        v = e.CalculateOnIntegrationPoints(MPM.MP_VELOCITY, pi)[0]
        vol = e.CalculateOnIntegrationPoints(MPM.MP_VOLUME, pi)[0]
        m = e.CalculateOnIntegrationPoints(MPM.MP_MASS, pi)[0]
        pts.append((x[0], x[1], v[0], v[1], vol, m))
    return pts


def measure(pts, axis, base):
    ek = sum(0.5 * m * (u * u + w * w) for _, _, u, w, _, m in pts)
    spans = sorted((x - 0.5 * math.sqrt(a), x + 0.5 * math.sqrt(a)) for x, _, _, _, a, _ in pts)
    front = axis
    for lo, hi in spans:
        if lo > front + (hi - lo):
            break
        front = max(front, hi)
    edges = sorted((x + 0.5 * math.sqrt(a), m) for x, _, _, _, a, m in pts)
    total, below, reach = sum(m for *_, m in pts), 0.0, axis
    for edge, m in edges:
        reach, below = edge, below + m
        if below >= 0.995 * total:
            break
    height = max(y + 0.5 * math.sqrt(a) for x, y, _, _, a, _ in pts if x - 0.5 * math.sqrt(a) < axis + math.sqrt(a))
    return ek, front, reach, height - base, max(x + 0.5 * math.sqrt(a) for x, _, _, _, a, _ in pts)


class Run(MpmAnalysis):
    n, peak, axis, base, d0 = 0, 0.0, None, None, None

    def FinalizeSolutionStep(self):
        super().FinalizeSolutionStep()
        self.n += 1
        if self.n % every:
            return
        mp = model["MPM_Material"]
        pts = gauge(mp)
        if not all(all(math.isfinite(c) for c in p) for p in pts):
            sys.exit(f"{out}: step {self.n}: a material point is not finite")
        if self.axis is None:
            self.axis = 0.0
            self.base = 0.0
        ek, front, reach, height, far = measure(pts, self.axis, self.base)
        t = mp.ProcessInfo[KM.TIME]
        print(f"ROW t={t:.4f} points={len(pts)} ek={ek:.4e} front={front:.5f} reach={reach:.5f} farthest={far:.5f} height={height:.5f}", flush=True)
        self.peak = max(self.peak, ek)
        if self.peak > 0 and ek < 0.01 * self.peak and t > 0.05:
            print(f"END t={t:.4f} front={front:.5f} reach={reach:.5f} height={height:.5f}", flush=True)
            with open(f"{out}/points-at-rest.csv", "w") as f:  # the deposit, to read as ours is read
                f.write("x,y,volume,mass\n")
                for x, y, _, _, vol, m in pts:
                    f.write(f"{x!r},{y!r},{vol!r},{m!r}\n")
            self.time = self.end_time


Run(model, params).Run()
