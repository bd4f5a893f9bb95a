import sys, json
import KratosMultiphysics as KM
import KratosMultiphysics.MPMApplication as MPM
from KratosMultiphysics.MPMApplication.mpm_analysis import MpmAnalysis
out = sys.argv[1]
params = KM.Parameters(open(f"{out}/ProjectParameters.json").read())
params["problem_data"]["end_time"].SetDouble(float(sys.argv[2]))
model = KM.Model()
class A(MpmAnalysis):
    n = 0
    def FinalizeSolutionStep(self):
        super().FinalizeSolutionStep()
        self.n += 1
        if self.n % int(sys.argv[3] if len(sys.argv) > 3 else 1000) == 0 and self.n >= int(sys.argv[4] if len(sys.argv) > 4 else 0):
            mp = model["MPM_Material"]
            xs = [e.CalculateOnIntegrationPoints(MPM.MP_COORD, mp.ProcessInfo)[0] for e in mp.Elements]
            vs = [e.CalculateOnIntegrationPoints(MPM.MP_VELOCITY, mp.ProcessInfo)[0] for e in mp.Elements]
            if xs:
                import math as _m; nan = sum(1 for x in xs if not all(_m.isfinite(c) for c in x)); print("PROBE", self.n, len(xs), nan, max(x[0] for x in xs), max(x[1] for x in xs), min(x[1] for x in xs), max(abs(v[0]) + abs(v[1]) for v in vs), flush=True)
            else:
                print("PROBE", self.n, 0, flush=True)
a = A(model, params)
a.Run()
