#!/usr/bin/env python3
"""Checks mpm against Gmsh and VTK (run through scripts/check-interop.sh).

(a) Gmsh writes tri, quad and mixed meshes in MSH 4.1 and 2.2, ASCII and
    binary; `mpm mesh --json` must report the node, cell and group counts
    that Gmsh itself reports when it reads the file back.
(b) Every VTU file mpm writes is read back with VTK's reader; point counts
    and values must match exactly.
"""
import json
import os
import subprocess
import sys
import tempfile

import gmsh
import numpy as np
import pyvista as pv

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_fixtures  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
MPM = os.path.join(ROOT, "target", "release", "mpm")
FAILS = []
CHECKS = [0]


def check(ok, what):
    CHECKS[0] += 1
    if not ok:
        FAILS.append(what)
        print("FAIL:", what)


def mpm(*args):
    r = subprocess.run([MPM, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"mpm {' '.join(args)} failed: {r.stderr.strip()}")
    return r.stdout


def build(kind):
    g = gmsh.model.geo
    if kind == "mixed":
        # the fixtures' mixed model: quads and triangles, sparse node tags
        make_fixtures.mixed_model()
        return
    p = [g.addPoint(x, y, 0, 0.4) for x, y in [(0, 0), (3, 0), (3, 2), (0, 2)]]
    l = [g.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
    s = g.addPlaneSurface([g.addCurveLoop(l)])
    g.synchronize()
    if kind == "quad":
        gmsh.model.mesh.setTransfiniteCurve(l[0], 8)
        gmsh.model.mesh.setTransfiniteCurve(l[2], 8)
        gmsh.model.mesh.setTransfiniteCurve(l[1], 6)
        gmsh.model.mesh.setTransfiniteCurve(l[3], 6)
        gmsh.model.mesh.setTransfiniteSurface(s)
        gmsh.model.mesh.setRecombine(2, s)
    gmsh.model.addPhysicalGroup(2, [s], name="soil")
    gmsh.model.addPhysicalGroup(1, [l[0]], name="bottom")
    gmsh.model.addPhysicalGroup(1, [l[2]], name="top")
    gmsh.model.addPhysicalGroup(1, [l[1], l[3]], name="sides")
    gmsh.model.mesh.generate(2)


def gmsh_counts():
    """What Gmsh reports for the mesh it holds."""
    tags, _, _ = gmsh.model.mesh.getNodes()
    out = {"nodes": len(tags), "tri3": 0, "quad4": 0, "groups": {}}
    for t, key in ((2, "tri3"), (3, "quad4")):
        et, _ = gmsh.model.mesh.getElementsByType(t)
        out[key] = len(et)
    for dim, ptag in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(dim, ptag) or str(ptag)
        elems = set()
        for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, ptag):
            _, etags, _ = gmsh.model.mesh.getElements(dim, ent)
            for block in etags:
                elems.update(int(e) for e in block)
        ntags, _ = gmsh.model.mesh.getNodesForPhysicalGroup(dim, ptag)
        out["groups"][name] = (dim, len(elems), len(ntags))
    return out


def check_mesh_vtu(path, tmp, report):
    """(b) mesh VTU: points are the Gmsh nodes, cell areas from the points."""
    vtu = os.path.join(tmp, "mesh.vtu")
    mpm("mesh", path, "-o", vtu)
    m = pv.read(vtu)
    check(m.n_points == report["nodes"], f"{path}: VTU points {m.n_points} vs {report['nodes']}")
    check(m.n_cells == report["cells"], f"{path}: VTU cells {m.n_cells} vs {report['cells']}")
    gmsh.clear()
    gmsh.open(path)  # the coordinates as Gmsh reads them from the file
    ntags, coords, _ = gmsh.model.mesh.getNodes()
    ref = {int(t): coords[3 * i:3 * i + 2] for i, t in enumerate(ntags)}
    pts = np.asarray(m.points)
    tag = np.asarray(m.point_data["gmsh_tag"])
    same = all(np.array_equal(pts[i, :2], ref[int(tag[i])]) for i in range(m.n_points))
    check(same, f"{path}: VTU point coordinates equal Gmsh's node coordinates")
    area = np.asarray(m.cell_data["area"])
    conn = m.cell_connectivity
    offs = m.offset if not hasattr(m, 'cell_offsets') else m.cell_offsets
    ok = True
    for c in range(m.n_cells):
        ids = conn[offs[c]:offs[c + 1]]
        x, y = pts[ids, 0], pts[ids, 1]
        a = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        ok &= abs(a - area[c]) <= 1e-12 * max(a, 1e-30)
    check(ok, f"{path}: VTU cell areas equal the polygon areas of their points")
    check(abs(area.sum() - report["area"]) <= 1e-12 * report["area"], f"{path}: total area")


def check_seed_vtu(path, tmp, report):
    vtu = os.path.join(tmp, "particles.vtu")
    for ppc in (1, 4, 10):
        mpm("seed", path, "--ppc", str(ppc), "--density", "1800", "-o", vtu)
        p = pv.read(vtu)
        n = report["cells"] * ppc
        check(p.n_points == n and p.n_cells == n, f"{path}: {p.n_points} particles for {n}")
        vol = np.asarray(p.point_data["volume"])
        mass = np.asarray(p.point_data["mass"])
        check(abs(vol.sum() - report["area"]) <= 1e-12 * report["area"], f"{path} ppc {ppc}: volumes sum to the area")
        check(np.array_equal(mass, 1800.0 * vol), f"{path} ppc {ppc}: mass = rho * volume exactly")
        cell = np.asarray(p.point_data["cell"])
        check(cell.min() >= 0 and cell.max() < report["cells"] and np.all(np.diff(cell) >= 0), f"{path}: particle cells valid and sorted")


def main():
    tmp = tempfile.mkdtemp(prefix="mpm-interop-")
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    for kind in ("tri", "quad", "mixed"):
        for version in (4.1, 2.2):
            for binary in (0, 1):
                gmsh.clear()
                build(kind)
                gmsh.option.setNumber("Mesh.MshFileVersion", version)
                gmsh.option.setNumber("Mesh.Binary", binary)
                path = os.path.join(tmp, f"{kind}-{version}-{'bin' if binary else 'ascii'}.msh")
                gmsh.write(path)
                report = json.loads(mpm("mesh", path, "--json"))
                want = gmsh_counts()
                if version == 4.1:
                    # Gmsh reading its own 4.1 file back agrees; for 2.2 it
                    # duplicates elements that are in two physical groups, which
                    # mpm merges, so the model Gmsh wrote is the reference.
                    gmsh.clear()
                    gmsh.open(path)
                    check(gmsh_counts() == want, f"{path}: Gmsh reads back what it wrote")
                check(report["nodes"] == want["nodes"], f"{path}: nodes {report['nodes']} vs Gmsh {want['nodes']}")
                check(report["tri3"] == want["tri3"], f"{path}: triangles {report['tri3']} vs Gmsh {want['tri3']}")
                check(report["quad4"] == want["quad4"], f"{path}: quads {report['quad4']} vs Gmsh {want['quad4']}")
                got = {g["name"]: (g["dim"], g["entities"], g["nodes"]) for g in report["groups"]}
                check(got == want["groups"], f"{path}: groups {got} vs Gmsh {want['groups']}")
                check_mesh_vtu(path, tmp, report)
                check_seed_vtu(path, tmp, report)
                print(f"ok {os.path.basename(path)}: {report['nodes']} nodes, {report['tri3']} tri3, {report['quad4']} quad4, {len(got)} groups")
    gmsh.finalize()
    import run_checks  # noqa: E402  (solver output, once it exists)
    run_checks.check_all(mpm, check, tmp)
    run_checks.check_killed_run(MPM, check, tmp)
    print(f"{CHECKS[0] - len(FAILS)} passed, {len(FAILS)} failed")
    sys.exit(1 if FAILS else 0)


if __name__ == "__main__":
    main()
