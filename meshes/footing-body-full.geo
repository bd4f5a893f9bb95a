// A rigid strip footing as a body of its own cells on the soil, the whole
// domain (no symmetry plane): for loads that are not symmetric, an
// eccentric one. The soil, the footing's cells above its surface, and empty
// cells ("air") beside and above. quads = 1: regular quads of size h;
// quads = 0: Gmsh's triangles of size h.
// Regenerate with: python3 scripts/make_meshes.py --full 0.2
DefineConstant[ h = {0.2, Name "Parameters/h"} ];
DefineConstant[ quads = {1, Name "Parameters/quads"} ];
W = 5; H = 5; b = 1;   // half-width, depth, footing half-width (m)
t = 0.4; A = 1.2;      // footing height, air height (m)

Point(1) = {-W, 0, 0, h};
Point(2) = {W, 0, 0, h};
Point(3) = {W, H, 0, h};
Point(4) = {b, H, 0, h};
Point(5) = {-b, H, 0, h};
Point(6) = {-W, H, 0, h};
Point(7) = {-b, H + t, 0, h};
Point(8) = {b, H + t, 0, h};
Point(9) = {W, H + t, 0, h};
Point(10) = {-W, H + t, 0, h};
Point(11) = {-W, H + A, 0, h};
Point(12) = {-b, H + A, 0, h};
Point(13) = {b, H + A, 0, h};
Point(14) = {W, H + A, 0, h};
Line(1) = {1, 2};    // bottom
Line(2) = {2, 3};    // right side
Line(3) = {3, 4};    // surface, right
Line(4) = {4, 5};    // under the footing
Line(5) = {5, 6};    // surface, left
Line(6) = {6, 1};    // left side
Line(7) = {5, 7};    // footing's left side
Line(8) = {7, 8};    // top of the footing
Line(9) = {8, 4};    // footing's right side
Line(10) = {3, 9};   // right side, air
Line(11) = {9, 8};
Line(12) = {6, 10};  // left side, air
Line(13) = {10, 7};
Line(14) = {10, 11};
Line(15) = {11, 12}; // top of the air
Line(16) = {12, 7};
Line(17) = {12, 13};
Line(18) = {13, 8};
Line(19) = {13, 14};
Line(20) = {14, 9};
Curve Loop(1) = {1, 2, 3, 4, 5, 6};
Plane Surface(1) = {1};
Curve Loop(2) = {-4, -9, -8, -7};
Plane Surface(2) = {2};
Curve Loop(3) = {-3, 10, 11, 9};
Plane Surface(3) = {3};
Curve Loop(4) = {-5, 7, -13, -12};
Plane Surface(4) = {4};
Curve Loop(5) = {13, -16, -15, -14};
Plane Surface(5) = {5};
Curve Loop(6) = {8, -18, -17, 16};
Plane Surface(6) = {6};
Curve Loop(7) = {-11, -20, -19, 18};
Plane Surface(7) = {7};

If (quads)
  Transfinite Curve{1} = Round(2 * W / h) + 1;
  Transfinite Curve{4, 8, 17} = Round(2 * b / h) + 1;
  Transfinite Curve{3, 5, 11, 13, 15, 19} = Round((W - b) / h) + 1;
  Transfinite Curve{2, 6} = Round(H / h) + 1;
  Transfinite Curve{7, 9, 10, 12} = Round(t / h) + 1;
  Transfinite Curve{14, 16, 18, 20} = Round((A - t) / h) + 1;
  Transfinite Surface{1} = {1, 2, 3, 6};
  Transfinite Surface{2, 3, 4, 5, 6, 7};
  Recombine Surface{1, 2, 3, 4, 5, 6, 7};
EndIf

Physical Surface("soil") = {1};
Physical Surface("footing") = {2};
Physical Surface("air") = {3, 4, 5, 6, 7};
Physical Curve("bottom") = {1};
Physical Curve("sides") = {2, 6, 10, 12, 14, 20};
Physical Curve("surface") = {3, 5};
Physical Curve("base") = {4};
Physical Curve("top") = {8};
