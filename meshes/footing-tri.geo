// Strip-footing benchmark, half domain, unstructured 3-node triangles of
// size about h (the paper's Fig. 5), with a layer of empty cells ("air", no
// material) above the surface for the heave.
// Regenerate the .msh files with: python3 scripts/make_meshes.py
DefineConstant[ h = {0.5, Name "Parameters/h"} ];
DefineConstant[ A = {1.0, Name "Parameters/air"} ];
W = 5; H = 5; b = 1;

Point(1) = {0, 0, 0, h};
Point(2) = {W, 0, 0, h};
Point(3) = {W, H, 0, h};
Point(4) = {b, H, 0, h};
Point(5) = {0, H, 0, h};
Point(6) = {W, H + A, 0, h};
Point(7) = {0, H + A, 0, h};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 5};
Line(5) = {5, 1};
Line(6) = {3, 6};
Line(7) = {6, 7};
Line(8) = {7, 5};
Curve Loop(1) = {1, 2, 3, 4, 5};
Plane Surface(1) = {1};
Curve Loop(2) = {-4, -3, 6, 7, 8};
Plane Surface(2) = {2};
Mesh.Algorithm = 6;  // Frontal-Delaunay: well-shaped triangles

Physical Surface("soil") = {1};
Physical Surface("air") = {2};
Physical Curve("bottom") = {1};
Physical Curve("far") = {2, 6};
Physical Curve("surface") = {3};
Physical Curve("footing") = {4};
Physical Curve("symmetry") = {5, 8};
