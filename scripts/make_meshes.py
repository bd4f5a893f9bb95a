#!/usr/bin/env python3
"""Regenerate the benchmark meshes in meshes/ with Gmsh (pip install gmsh).

    python3 scripts/make_meshes.py                       # the committed set
    python3 scripts/make_meshes.py --quad 0.25 --tri 0.25 0.2
    python3 scripts/make_meshes.py --quad 0.1 --format 2.2 --binary --out /tmp

Each mesh is meshes/footing-<quad|tri>.geo at cell size h, written as
<out>/footing-<kind>-<h>.msh; --body and --wall mesh footing-body.geo (quads
and triangles) and wall.geo (quads) as <out>/<geo>-<kind>-<h>.msh; --full meshes footing-body-full.geo
(quads, the whole domain);
--graded KIND H E meshes footing-body.geo in quads or triangles at h = H,
graded to cells of E at the footing's edge, as
<out>/footing-body-graded-<kind>-<H>-<E>.msh; --tall H A [T] meshes it in
quads at h = H with A m of air above the soil (and a footing T m thick, not
0.4), as <out>/footing-body-tall-quad-<H>-<A>[-t<T>].msh.
"""
import argparse
import os
import sys

import gmsh

HERE = os.path.dirname(os.path.abspath(__file__))
MESHES = os.path.join(HERE, "..", "meshes")


def make(kind, h, out, version="4.1", binary=False, geo=None, edge=None, air=None, thickness=None):
    """Mesh footing-<kind>.geo at cell size h and write it; returns the path.
    With `geo` (footing-body, wall), that source with quads = 1 or 0, written
    as <geo>-<kind>-<h>.msh; with `edge`, graded to that size at the
    footing's edge, as <geo>-graded-<kind>-<h>-<edge>.msh; with `air`, that
    height of air above the soil, as <geo>-tall-<kind>-<h>-<air>.msh, and
    with `thickness` too, a footing that thick, as ...-<air>-t<thickness>.msh."""
    args = ["gmsh", "-setnumber", "h", repr(float(h))]
    if geo:
        args += ["-setnumber", "quads", "1" if kind == "quad" else "0"]
    if edge:
        args += ["-setnumber", "edge", repr(float(edge))]
    if air:
        args += ["-setnumber", "air", repr(float(air))]
    if thickness:
        args += ["-setnumber", "t", repr(float(thickness))]
    gmsh.initialize(args, readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(os.path.join(MESHES, f"{geo}.geo" if geo else f"footing-{kind}.geo"))
        gmsh.model.mesh.generate(2)
        gmsh.option.setNumber("Mesh.MshFileVersion", float(version))
        gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
        stem = f"{geo}-{kind}" if geo else f"footing-{kind}"
        path = os.path.join(out, f"{stem}-{h:g}.msh")
        if "." not in f"{h:g}":
            path = os.path.join(out, f"{stem}-{h:.1f}.msh")
        if edge:
            path = os.path.join(out, f"{geo}-graded-{kind}-{h:g}-{edge:g}.msh")
        if air:
            tail = f"-t{thickness:g}" if thickness else ""
            path = os.path.join(out, f"{geo}-tall-{kind}-{h:g}-{air:g}{tail}.msh")
        gmsh.write(path)
        return path
    finally:
        gmsh.finalize()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quad", type=float, nargs="*", default=None, help="cell sizes of regular quad meshes")
    ap.add_argument("--tri", type=float, nargs="*", default=None, help="cell sizes of unstructured triangle meshes")
    ap.add_argument("--body", type=float, nargs="*", default=None,
                    help="cell sizes of footing-body.geo, in quads and in triangles")
    ap.add_argument("--graded", nargs=3, action="append", default=None, metavar=("KIND", "H", "EDGE"),
                    help="footing-body.geo in KIND (quad, tri) at cell size H, graded to EDGE at the footing's edge")
    ap.add_argument("--tall", nargs="+", action="append", default=None, metavar="H AIR [T]",
                    help="footing-body.geo in quads at cell size H with AIR m of air above the soil "
                         "(and a footing T m thick)")
    ap.add_argument("--wall", type=float, nargs="*", default=None, help="cell sizes of wall.geo, in quads")
    ap.add_argument("--full", type=float, nargs="*", default=None,
                    help="cell sizes of footing-body-full.geo (the whole domain), in quads")
    ap.add_argument("--format", default="4.1", choices=["4.1", "2.2"])
    ap.add_argument("--binary", action="store_true")
    ap.add_argument("--out", default=MESHES)
    a = ap.parse_args()
    if all(v is None for v in (a.quad, a.tri, a.body, a.wall, a.graded, a.tall, a.full)):
        a.quad, a.tri, a.body, a.wall, a.full = [1.0, 0.5, 0.2], [0.5], [0.2], [0.2], [0.2]
        a.graded = [["quad", "0.2", "0.05"], ["tri", "0.2", "0.025"]]
        a.tall = [["0.2", "4"], ["0.2", "4", "2.4"]]
    os.makedirs(a.out, exist_ok=True)
    for kind, sizes in (("quad", a.quad or []), ("tri", a.tri or [])):
        for h in sizes:
            print(make(kind, h, a.out, a.format, a.binary), file=sys.stderr)
    for h in a.body or []:
        for kind in ("quad", "tri"):
            print(make(kind, h, a.out, a.format, a.binary, geo="footing-body"), file=sys.stderr)
    for kind, h, edge in a.graded or []:
        print(make(kind, float(h), a.out, a.format, a.binary, geo="footing-body", edge=float(edge)), file=sys.stderr)
    for tall in a.tall or []:
        if len(tall) not in (2, 3):
            ap.error(f"--tall takes H AIR [T], not {' '.join(tall)}")
        h, air, t = float(tall[0]), float(tall[1]), float(tall[2]) if len(tall) == 3 else None
        print(make("quad", h, a.out, a.format, a.binary, geo="footing-body", air=air, thickness=t), file=sys.stderr)
    for h in a.wall or []:
        print(make("quad", h, a.out, a.format, a.binary, geo="wall"), file=sys.stderr)
    for h in a.full or []:
        print(make("quad", h, a.out, a.format, a.binary, geo="footing-body-full"), file=sys.stderr)


if __name__ == "__main__":
    main()
