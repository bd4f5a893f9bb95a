// A smooth rigid retaining wall as a body of its own cells against the
// soil: soil of height H and length L on a smooth base, the wall on its
// left, from the base to e above the surface, a second smooth body on the
// right ("back", held: a far boundary that cannot pull), and empty cells
// ("air") above the soil for the passive heave. quads = 1: regular quads of size h;
// quads = 0: Gmsh's triangles. Regenerate with scripts/make_meshes.py --wall.
DefineConstant[ h = {0.2, Name "Parameters/h"} ];
DefineConstant[ quads = {1, Name "Parameters/quads"} ];
H = 4; L = 8;          // soil height and length (m)
tw = 0.4; e = 0.8;     // wall thickness, wall above the surface (m)

Point(1) = {-tw, 0, 0, h};
Point(2) = {0, 0, 0, h};
Point(3) = {L, 0, 0, h};
Point(4) = {L, H, 0, h};
Point(5) = {0, H, 0, h};
Point(6) = {-tw, H, 0, h};
Point(7) = {-tw, H + e, 0, h};
Point(8) = {0, H + e, 0, h};
Point(9) = {L, H + e, 0, h};
Line(1) = {2, 3};   // base under the soil
Line(2) = {3, 4};   // far side
Line(3) = {4, 5};   // soil surface
Line(4) = {5, 2};   // the wall's face
Line(5) = {1, 2};   // base under the wall
Line(6) = {6, 1};   // back of the wall
Line(7) = {5, 6};
Line(8) = {6, 7};   // back of the wall, above the soil
Line(9) = {7, 8};   // top of the wall
Line(10) = {8, 5};  // the wall's face, above the soil
Line(11) = {4, 9};  // far side, air
Line(12) = {9, 8};  // top of the air
Point(10) = {L + tw, 0, 0, h};
Point(11) = {L + tw, H, 0, h};
Point(12) = {L + tw, H + e, 0, h};
Line(13) = {3, 10};  // base under the back
Line(14) = {10, 11}; // right of the back
Line(15) = {11, 4};
Line(16) = {11, 12};
Line(17) = {12, 9};  // top of the back
Curve Loop(1) = {1, 2, 3, 4};
Plane Surface(1) = {1};
Curve Loop(2) = {5, -4, 7, 6};
Plane Surface(2) = {2};
Curve Loop(3) = {-7, -10, -9, -8};
Plane Surface(3) = {3};
Curve Loop(4) = {-3, 11, 12, 10};
Plane Surface(4) = {4};
Curve Loop(5) = {13, 14, 15, -2};
Plane Surface(5) = {5};
Curve Loop(6) = {-15, 16, 17, -11};
Plane Surface(6) = {6};

If (quads)
  Transfinite Curve{1, 3, 12} = Round(L / h) + 1;
  Transfinite Curve{5, 7, 9, 13, 15, 17} = Round(tw / h) + 1;
  Transfinite Curve{2, 4, 6, 14} = Round(H / h) + 1;
  Transfinite Curve{8, 10, 11, 16} = Round(e / h) + 1;
  Transfinite Surface{1, 2, 3, 4, 5, 6};
  Recombine Surface{1, 2, 3, 4, 5, 6};
EndIf

Physical Surface("soil") = {1};
Physical Surface("wall") = {2, 3};
Physical Surface("back") = {5, 6};
Physical Surface("air") = {4};
Physical Curve("base") = {1, 5, 13};
Physical Curve("far") = {2, 11};
Physical Curve("surface") = {3};
Physical Curve("face") = {4, 10};
