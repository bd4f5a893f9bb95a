// A block on a rigid floor, for the incline benchmark (gravity tilted by
// the incline's angle): a floor of its own cells ("floor", 4 m x 0.2 m), a
// 1 m x 0.3 m block on it ("block", from x = 0.5 m), and empty cells
// ("air") around the block for it to slide into. Regular quads of size h.
DefineConstant[ h = {0.1, Name "Parameters/h"} ];
L = 4; T = 0.2;            // floor length and thickness (m)
x0 = 0.5; B = 1; D = 0.3;  // block start, length and height (m)
A = 0.4;                   // height above the floor (m)

Point(1) = {0, 0, 0, h};
Point(2) = {L, 0, 0, h};
Point(3) = {L, T, 0, h};
Point(4) = {x0 + B, T, 0, h};
Point(5) = {x0, T, 0, h};
Point(6) = {0, T, 0, h};
Point(7) = {0, T + D, 0, h};
Point(8) = {x0, T + D, 0, h};
Point(9) = {x0 + B, T + D, 0, h};
Point(10) = {L, T + D, 0, h};
Point(11) = {0, T + A, 0, h};
Point(12) = {x0, T + A, 0, h};
Point(13) = {x0 + B, T + A, 0, h};
Point(14) = {L, T + A, 0, h};
// the floor's top, split at the block's ends
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 5};
Line(5) = {5, 6}; Line(6) = {6, 1};
// verticals
Line(7) = {6, 7}; Line(8) = {5, 8}; Line(9) = {4, 9}; Line(10) = {3, 10};
Line(11) = {7, 11}; Line(12) = {8, 12}; Line(13) = {9, 13}; Line(14) = {10, 14};
// horizontals
Line(15) = {7, 8}; Line(16) = {8, 9}; Line(17) = {9, 10};
Line(18) = {11, 12}; Line(19) = {12, 13}; Line(20) = {13, 14};
Curve Loop(1) = {1, 2, 3, 4, 5, 6};
Plane Surface(1) = {1};                       // floor
Curve Loop(2) = {-4, 9, -16, -8};
Plane Surface(2) = {2};                       // block
Curve Loop(3) = {-5, 8, -15, -7};
Plane Surface(3) = {3};
Curve Loop(4) = {-3, 10, -17, -9};
Plane Surface(4) = {4};
Curve Loop(5) = {15, 12, -18, -11};
Plane Surface(5) = {5};
Curve Loop(6) = {16, 13, -19, -12};
Plane Surface(6) = {6};
Curve Loop(7) = {17, 14, -20, -13};
Plane Surface(7) = {7};

Transfinite Curve{1} = Round(L / h) + 1;
Transfinite Curve{5, 15, 18} = Round(x0 / h) + 1;
Transfinite Curve{4, 16, 19} = Round(B / h) + 1;
Transfinite Curve{3, 17, 20} = Round((L - x0 - B) / h) + 1;
Transfinite Curve{2, 6} = Round(T / h) + 1;
Transfinite Curve{7, 8, 9, 10} = Round(D / h) + 1;
Transfinite Curve{11, 12, 13, 14} = Round((A - D) / h) + 1;
Transfinite Surface{1} = {1, 2, 3, 6};
Transfinite Surface{2, 3, 4, 5, 6, 7};
Recombine Surface{1, 2, 3, 4, 5, 6, 7};

Physical Surface("floor") = {1};
Physical Surface("block") = {2};
Physical Surface("air") = {3, 4, 5, 6, 7};
Physical Curve("bottom") = {1};
