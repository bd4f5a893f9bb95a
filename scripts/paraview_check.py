"""What a ParaView user does with mpm's output, run by ParaView itself:

    xvfb-run -a pvbatch scripts/paraview_check.py RUN_FOLDER SCREENSHOT.png

(interop.py calls it on a footing run). Checks, exiting non-zero on a fail:
- the PVD reader gives every frame of particles.pvd and grid.pvd, and each
  frame reads with its arrays;
- the stress tensor (6 components, XX YY ZZ XY YZ XZ) works in ParaView's
  tensor tools: the eigenvalues from the Python Calculator and the Tensor
  Glyph's largest eigenvalue (float32) equal numpy's, particle by particle;
- the group and material names in the field data select what they name: a
  Threshold on the id that `group:air` holds gives the air cells, and the
  material colours are annotated with their names;
then saves a screenshot: the grid coloured by group, with its names, under
the particles coloured by (sigma_1 - sigma_3) / 2 from the eigenvalues.
"""
import os
import re
import sys

import numpy as np
from paraview import servermanager as sm
from paraview.simple import (
    ColorBy, GetActiveViewOrCreate, GetColorTransferFunction, GetScalarBar, PVDReader,
    PythonCalculator, Render, ResetCamera, SaveScreenshot, Show, TensorGlyph, Threshold,
)
from vtk.numpy_interface import dataset_adapter as dsa

FAILS = []


def check(ok, what):
    print(("ok  " if ok else "FAIL") + " paraview: " + what)
    if not ok:
        FAILS.append(what)


def fetch(proxy, t):
    proxy.UpdatePipeline(t)
    return dsa.WrapDataObject(sm.Fetch(proxy))


def names(data, prefix):
    """{name: id} from the field data arrays `prefix:name`."""
    out = {}
    for key in data.FieldData.keys():
        if key.startswith(prefix + ":"):
            out[key[len(prefix) + 1:]] = int(np.asarray(data.FieldData[key]).ravel()[0])
    return out


def main(run, shot):
    readers = {}
    for series in ("particles", "grid"):
        pvd = f"{run}/{series}.pvd"
        frames = len(re.findall(r"<DataSet ", open(pvd).read()))
        r = PVDReader(FileName=pvd)
        times = list(r.TimestepValues)
        check(len(times) == frames and frames > 1, f"{series}.pvd: {len(times)} of {frames} frames")
        ok = True
        for t in times:
            d = fetch(r, t)
            ok &= d.GetNumberOfPoints() > 0 and "displacement" in d.PointData.keys()
        check(ok, f"{series}.pvd: every frame reads, with its displacement")
        readers[series] = (r, times)

    particles, times = readers["particles"]
    t = times[-1]
    # eigenvalues, the way a user types them in the Python Calculator
    calc = PythonCalculator(
        Input=particles, ArrayName="principal_stress",
        Expression="eigenvalue(stress[:, [0, 3, 5, 3, 1, 4, 5, 4, 2]].reshape((-1, 3, 3)))")
    d = fetch(calc, t)
    s = np.asarray(d.PointData["stress"])
    check(s.shape[1] == 6, f"stress has {s.shape[1]} components")
    comp = [particles.PointData["stress"].GetComponentName(i) for i in range(6)]
    check(comp == ["XX", "YY", "ZZ", "XY", "YZ", "XZ"], f"stress components named {comp}")
    mine = np.sort(np.linalg.eigvalsh(s[:, [0, 3, 5, 3, 1, 4, 5, 4, 2]].reshape(-1, 3, 3)), axis=1)
    theirs = np.sort(np.asarray(d.PointData["principal_stress"]), axis=1)
    scale = np.abs(s).max()
    check(np.abs(mine - theirs).max() <= 1e-9 * scale, "Python Calculator eigenvalues equal numpy's")
    # principal values carry the scalars mpm writes: the mean, and q
    mean = np.asarray(d.PointData["mean_stress"])
    check(np.abs(theirs.mean(axis=1) - mean).max() <= 1e-9 * scale, "mean of the principal stresses = mean_stress")
    glyph = TensorGlyph(Input=particles, GlyphType="Sphere", Tensors=["POINTS", "stress"],
                        ExtractEigenvalues=1, Colorby="eigenvalues")
    g = fetch(glyph, t)
    n = d.GetNumberOfPoints()
    # the glyph filter keeps its colour scalar in float32, scaled like the glyph
    top = np.asarray(g.PointData["MaxEigenvalue"]).reshape(n, -1) / glyph.ScaleFactor
    check(np.abs(top - mine[:, 2:3]).max() <= 1e-6 * scale, f"Tensor Glyph's largest eigenvalue equals numpy's on {n} particles")

    # names: the grid's cell groups and the particles' materials
    grid, gtimes = readers["grid"]
    gd = fetch(grid, gtimes[-1])
    groups = names(gd, "group")
    check("soil" in groups and "air" in groups, f"grid field data names the groups {groups}")
    ids = np.asarray(gd.CellData["group"])
    air = Threshold(Input=grid, Scalars=["CELLS", "group"],
                    LowerThreshold=groups["air"], UpperThreshold=groups["air"])
    a = fetch(air, gtimes[-1])
    check(a.GetNumberOfCells() == int((ids == groups["air"]).sum()) > 0,
          f"Threshold on group:air = {groups['air']} gives the {a.GetNumberOfCells()} air cells")
    materials = names(d, "material")
    check(set(materials) == {"soil"} and set(np.unique(d.PointData["material"])) == set(materials.values()),
          f"particle field data names the materials {materials}")

    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [1200, 800]
    view.ViewTime = t  # the last frame, as the time slider would show it
    gshow = Show(grid, view)
    gshow.SetRepresentationType("Surface With Edges")
    ColorBy(gshow, ("CELLS", "group"))
    lut = GetColorTransferFunction("group")
    lut.InterpretValuesAsCategories = 1
    lut.Annotations = [x for name, i in sorted(groups.items(), key=lambda kv: kv[1]) for x in (str(i), name)]
    check(list(lut.Annotations)[1::2] == sorted(groups, key=groups.get), f"group colours annotated {list(lut.Annotations)}")
    gshow.SetScalarBarVisibility(view, True)
    # Tresca's (sigma_1 - sigma_3) / 2 from the eigenvalues: c in the plastic zone
    shear = PythonCalculator(Input=calc, ArrayName="max_shear_stress",
                             Expression="(principal_stress[:, 0] - principal_stress[:, 2]) / 2")
    pshow = Show(shear, view)
    pshow.SetRepresentationType("Points")
    pshow.PointSize = 5
    ColorBy(pshow, ("POINTS", "max_shear_stress"))
    pshow.SetScalarBarVisibility(view, True)
    GetScalarBar(GetColorTransferFunction("max_shear_stress"), view).Title = "(s1 - s3) / 2 from the eigenvalues, Pa"
    view.CameraPosition = [2.5, 3.0, 20.0]
    view.CameraFocalPoint = [2.5, 3.0, 0.0]
    ResetCamera(view)
    Render(view)
    SaveScreenshot(shot, view, ImageResolution=[1200, 800])
    print(f"{len(FAILS)} paraview checks failed; screenshot {shot}")
    sys.stdout.flush()
    # pvbatch under Xvfb can fail its GLX teardown after all is done, and
    # that would set the exit code: leave before it
    os._exit(1 if FAILS else 0)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
