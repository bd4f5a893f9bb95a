// A rigid strip footing as a body of its own cells on the soil, half
// domain: the soil, the footing's cells above its surface, and empty cells
// ("air", no material) beside and above for the heave and the penetration.
// quads = 1: regular quads of size h; quads = 0: Gmsh's triangles of size h.
// edge > 0: graded from h to cells of size edge at the footing's edge, where
// the rigid footing's stress is singular (quads then Gmsh's, unstructured).
// air: the height of the mesh above the soil (taller for a penetration
// with the mesh following the footing, whose air moves down with it).
// t: the footing's height (thicker for a penetration deeper than it, so
// that the soil beside it cannot flow over its top).
// Regenerate the .msh files with: python3 scripts/make_meshes.py --body ...
// (--graded quad|tri h edge for the graded ones, --tall h air [t] for the tall)
DefineConstant[ h = {0.2, Name "Parameters/h"} ];
DefineConstant[ quads = {1, Name "Parameters/quads"} ];
DefineConstant[ edge = {0, Name "Parameters/edge"} ];
DefineConstant[ air = {1.2, Name "Parameters/air"} ];
DefineConstant[ t = {0.4, Name "Parameters/t"} ];
W = 5; H = 5; b = 1;   // half-width, depth, footing half-width (m)
A = air;               // t: footing height, A: air height (m)

Point(1) = {0, 0, 0, h};
Point(2) = {W, 0, 0, h};
Point(3) = {W, H, 0, h};
Point(4) = {b, H, 0, h};
Point(5) = {0, H, 0, h};
Point(6) = {0, H + t, 0, h};
Point(7) = {b, H + t, 0, h};
Point(8) = {W, H + t, 0, h};
Point(9) = {0, H + A, 0, h};
Point(10) = {b, H + A, 0, h};
Point(11) = {W, H + A, 0, h};
Line(1) = {1, 2};    // bottom
Line(2) = {2, 3};    // far side
Line(3) = {3, 4};    // free surface
Line(4) = {4, 5};    // under the footing
Line(5) = {5, 1};    // symmetry axis
Line(6) = {5, 6};    // symmetry axis, footing
Line(7) = {6, 7};    // top of the footing
Line(8) = {7, 4};    // side of the footing
Line(9) = {3, 8};    // far side, air
Line(10) = {8, 7};
Line(11) = {6, 9};   // symmetry axis, air
Line(12) = {9, 10};  // top of the air
Line(13) = {10, 7};
Line(14) = {8, 11};  // far side, air
Line(15) = {11, 10}; // top of the air
Curve Loop(1) = {1, 2, 3, 4, 5};
Plane Surface(1) = {1};
Curve Loop(2) = {-4, -8, -7, -6};
Plane Surface(2) = {2};
Curve Loop(3) = {-3, 9, 10, 8};
Plane Surface(3) = {3};
Curve Loop(4) = {7, -13, -12, -11};
Plane Surface(4) = {4};
Curve Loop(5) = {-10, 14, 15, 13};
Plane Surface(5) = {5};

If (edge > 0)
  // cells of size edge at the footing's edge (point 4), growing to h by a
  // distance of 1 m; quads: Blossom's full-quad recombination
  Field[1] = Distance;
  Field[1].PointsList = {4};
  Field[2] = Threshold;
  Field[2].InField = 1;
  Field[2].SizeMin = edge;
  Field[2].SizeMax = h;
  Field[2].DistMin = edge;
  Field[2].DistMax = 1.0;
  Background Field = 2;
  Mesh.MeshSizeExtendFromBoundary = 0;
  Mesh.MeshSizeFromPoints = 0;
  If (quads)
    Mesh.Algorithm = 8;
    Mesh.RecombinationAlgorithm = 3;
    Recombine Surface{1, 2, 3, 4, 5};
  EndIf
ElseIf (quads)
  Transfinite Curve{1} = Round(W / h) + 1;
  Transfinite Curve{4, 7, 12} = Round(b / h) + 1;
  Transfinite Curve{3, 10, 15} = Round((W - b) / h) + 1;
  Transfinite Curve{2, 5} = Round(H / h) + 1;
  Transfinite Curve{6, 8, 9} = Round(t / h) + 1;
  Transfinite Curve{11, 13, 14} = Round((A - t) / h) + 1;
  Transfinite Surface{1} = {1, 2, 3, 5};
  Transfinite Surface{2, 3, 4, 5};
  Recombine Surface{1, 2, 3, 4, 5};
EndIf

Physical Surface("soil") = {1};
Physical Surface("footing") = {2};
Physical Surface("air") = {3, 4, 5};
Physical Curve("bottom") = {1};
Physical Curve("far") = {2, 9, 14};
Physical Curve("surface") = {3};
Physical Curve("base") = {4};
Physical Curve("top") = {7};
Physical Curve("symmetry") = {5, 6, 11};
