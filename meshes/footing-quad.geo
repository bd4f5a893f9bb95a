// Strip-footing benchmark, half domain, regular quads of size h, with a
// layer of empty cells ("air", no material) above the surface for the heave.
// Regenerate the .msh files with: python3 scripts/make_meshes.py
DefineConstant[ h = {0.5, Name "Parameters/h"} ];
DefineConstant[ A = {1.0, Name "Parameters/air"} ];
W = 5; H = 5; b = 1;   // half-width, depth, footing half-width (m)

Point(1) = {0, 0, 0};
Point(2) = {W, 0, 0};
Point(3) = {W, H, 0};
Point(4) = {b, H, 0};
Point(5) = {0, H, 0};
Point(6) = {W, H + A, 0};
Point(7) = {0, H + A, 0};
Line(1) = {1, 2};  // bottom
Line(2) = {2, 3};  // far side
Line(3) = {3, 4};  // free surface
Line(4) = {4, 5};  // footing
Line(5) = {5, 1};  // symmetry axis
Line(6) = {3, 6};  // far side, air
Line(7) = {6, 7};  // top of the air
Line(8) = {7, 5};  // symmetry axis, air
Curve Loop(1) = {1, 2, 3, 4, 5};
Plane Surface(1) = {1};
Curve Loop(2) = {-4, -3, 6, 7, 8};
Plane Surface(2) = {2};

Transfinite Curve{1, 7} = Round(W / h) + 1;
Transfinite Curve{2, 5} = Round(H / h) + 1;
Transfinite Curve{3} = Round((W - b) / h) + 1;
Transfinite Curve{4} = Round(b / h) + 1;
Transfinite Curve{6, 8} = Round(A / h) + 1;
Transfinite Surface{1} = {1, 2, 3, 5};
Transfinite Surface{2} = {5, 3, 6, 7};
Recombine Surface{1, 2};

Physical Surface("soil") = {1};
Physical Surface("air") = {2};
Physical Curve("bottom") = {1};
Physical Curve("far") = {2, 6};
Physical Curve("surface") = {3};
Physical Curve("footing") = {4};
Physical Curve("symmetry") = {5, 8};
