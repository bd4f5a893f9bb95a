#!/usr/bin/env python3
"""Write the Gmsh-made test fixtures in tests/fixtures (pip install gmsh).

    python3 scripts/make_fixtures.py [--out tests/fixtures]

mixed-*.msh: one mixed tri/quad mesh with sparse node tags in MSH 4.1 and
2.2, ASCII and binary; the readers must give the same mesh from each. The
others are meshes mpm must refuse with a clear message.
"""
import argparse
import os

import gmsh

HERE = os.path.dirname(os.path.abspath(__file__))


def mixed_model():
    """A 2 x 1 block: left half regular quads, right half triangles."""
    occ = gmsh.model.geo
    p = [occ.addPoint(x, y, 0, 0.35) for x, y in [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)]]
    l = [occ.addLine(p[i], p[(i + 1) % 6]) for i in range(6)]  # bottom-left, bottom-right, right, top-right, top-left, left
    mid = occ.addLine(p[1], p[4])
    left = occ.addPlaneSurface([occ.addCurveLoop([l[0], mid, l[4], l[5]])])
    right = occ.addPlaneSurface([occ.addCurveLoop([l[1], l[2], l[3], -mid])])
    occ.synchronize()
    for c in (l[0], mid, l[4], l[5]):
        gmsh.model.mesh.setTransfiniteCurve(c, 4)
    gmsh.model.mesh.setTransfiniteSurface(left)
    gmsh.model.mesh.setRecombine(2, left)
    gmsh.model.addPhysicalGroup(2, [left, right], name="soil")
    gmsh.model.addPhysicalGroup(2, [right], name="clay")
    gmsh.model.addPhysicalGroup(1, [l[5]], name="symmetry")
    gmsh.model.addPhysicalGroup(1, [l[3], l[4]], name="top")
    gmsh.model.addPhysicalGroup(0, [p[0]], name="corner")
    gmsh.model.mesh.generate(2)
    # Sparse, non-contiguous node tags
    tags, _, _ = gmsh.model.mesh.getNodes()
    gmsh.model.mesh.renumberNodes(list(tags), [int(t) * 10 + 7 for t in tags])


def write(path, version, binary):
    gmsh.option.setNumber("Mesh.MshFileVersion", version)
    gmsh.option.setNumber("Mesh.Binary", binary)
    gmsh.write(path)


def session(fn):
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        fn()
    finally:
        gmsh.finalize()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(HERE, "..", "tests", "fixtures"))
    out = ap.parse_args().out
    os.makedirs(out, exist_ok=True)
    f = lambda name: os.path.join(out, name)

    def mixed():
        mixed_model()
        for v, tag in ((4.1, "41"), (2.2, "22")):
            for b, kind in ((0, "ascii"), (1, "binary")):
                write(f(f"mixed-{tag}-{kind}.msh"), v, b)

    def second_order():
        mixed_model()
        gmsh.model.mesh.setOrder(2)
        write(f("tri6-41.msh"), 4.1, 0)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)
        gmsh.model.mesh.setOrder(1)
        gmsh.model.mesh.setOrder(2)
        write(f("quad8-22.msh"), 2.2, 0)

    def three_d():
        gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.6)
        gmsh.model.mesh.generate(3)
        write(f("tet-41.msh"), 4.1, 0)

    def tilted():
        p = [gmsh.model.geo.addPoint(x, y, z, 0.5) for x, y, z in [(0, 0, 0), (1, 0, 0), (1, 1, 1), (0, 1, 1)]]
        l = [gmsh.model.geo.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
        gmsh.model.geo.addPlaneSurface([gmsh.model.geo.addCurveLoop(l)])
        gmsh.model.geo.synchronize()
        gmsh.model.mesh.generate(2)
        write(f("tilted-41.msh"), 4.1, 0)

    def partitioned():
        mixed_model()
        gmsh.model.mesh.partition(2)
        write(f("partitioned-41.msh"), 4.1, 0)
        write(f("partitioned-22.msh"), 2.2, 0)

    for fn in (mixed, second_order, three_d, tilted, partitioned):
        session(fn)
    print("fixtures written to", out)


if __name__ == "__main__":
    main()
