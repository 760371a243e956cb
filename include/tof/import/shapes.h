#pragma once
// Tessellated primitives: the scene file's built-in shapes and VRML97's Box, Sphere, Cylinder
// and Cone. Curved surfaces are fine enough that every point of every triangle lies within
// 0.2% of the true surface (0.5% is the documented bound); their vertex normals are exact.
#include "tof/import/mesh.h"

namespace tof {

// Segments around a full circle for curved primitives. The flat facets then deviate from the
// true surface by at most about (pi / segments)^2 of the radius.
inline constexpr int kCircleSegments = 96;

// Centred, in the z = 0 plane, facing +z.
Mesh make_plane(double width_m, double height_m);
// Centred, axis-aligned, outward faces.
Mesh make_box(double x_m, double y_m, double z_m);
// Centred.
Mesh make_sphere(double radius_m);
// Axis along y, centred (VRML97 Cylinder).
Mesh make_cylinder(double radius_m, double height_m, bool side, bool top, bool bottom);
// Axis along y, centred, apex at +height/2 (VRML97 Cone).
Mesh make_cone(double bottom_radius_m, double height_m, bool side, bool bottom);

// A mesh of one default material (diffuse 0.8, NIR reflectivity 0.8).
void assign_single_material(Mesh& mesh, const Material& material);

}  // namespace tof
