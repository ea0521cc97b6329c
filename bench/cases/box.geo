// Filled in by bench/compare: the STL body (surface 1), prism layers
// extruded along its normals when asked, the domain box around it.
Merge "@STL@";
Geometry.ExtrudeReturnLateralEntities = 0;
@EXTRUDE@
p = newp;
@POINTS@
l = newl;
Line(l) = {p, p+1}; Line(l+1) = {p+1, p+2}; Line(l+2) = {p+2, p+3}; Line(l+3) = {p+3, p};
Line(l+4) = {p+4, p+5}; Line(l+5) = {p+5, p+6}; Line(l+6) = {p+6, p+7}; Line(l+7) = {p+7, p+4};
Line(l+8) = {p, p+4}; Line(l+9) = {p+1, p+5}; Line(l+10) = {p+2, p+6}; Line(l+11) = {p+3, p+7};
c = newll;
Curve Loop(c) = {l, l+1, l+2, l+3};              // zmin
Curve Loop(c+1) = {l+4, l+5, l+6, l+7};          // zmax
Curve Loop(c+2) = {l, l+9, -(l+4), -(l+8)};      // ymin
Curve Loop(c+3) = {l+2, l+11, -(l+6), -(l+10)};  // ymax
Curve Loop(c+4) = {l+3, l+8, -(l+7), -(l+11)};   // xmin
Curve Loop(c+5) = {l+1, l+10, -(l+5), -(l+9)};   // xmax
s = news;
For k In {0:5}
  Plane Surface(s+k) = {c+k};
EndFor
sl = newsl;
Surface Loop(sl) = {s:s+5};
Surface Loop(sl+1) = {outer};
v = newv;
Volume(v) = {sl, sl+1};
Physical Surface("@WALL@") = {1};
@PHYSICAL@
Physical Volume("fluid") = {v, blvol[]};
// Sizes: the body keeps the STL's triangles (the wall size), the box
// corners carry the far size, and gmsh interpolates between them. (A
// Distance + Threshold field would control the growth rate, but gmsh 4.8
// spends minutes evaluating it on a discrete surface.)
Mesh.MeshSizeExtendFromBoundary = 1;
Mesh.MeshSizeFromPoints = 1;
Mesh.MeshSizeFromCurvature = 0;
Mesh.Algorithm3D = 1;
