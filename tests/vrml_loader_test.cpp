// VRML97 files in the styles other tools write, loaded through Coin3D and compared with
// expectations worked out by hand (bounds, counts, areas, normals).
#include <zlib.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "test_util.h"
#include "tof/import/model_loader.h"
#include "tof/import/shapes.h"

using namespace tof;
using ::testing::HasSubstr;

namespace {

Mesh load_text(const std::string& text, const std::string& name = "model.wrl") {
  test::TempDir dir;
  return load_vrml(dir.write(name, text));
}

void expect_bounds(const Mesh& m, Eigen::Vector3f lo, Eigen::Vector3f hi, float tol = 1e-5f) {
  auto [a, b] = m.bounds();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a[i], lo[i], tol) << "min[" << i << "]";
    EXPECT_NEAR(b[i], hi[i], tol) << "max[" << i << "]";
  }
}

double area(const Mesh& m) {
  double total = 0;
  for (const auto& t : m.triangles) {
    auto p = [&](uint32_t i) { return Eigen::Vector3d(m.positions[i].x, m.positions[i].y, m.positions[i].z); };
    total += 0.5 * (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).norm();
  }
  return total;
}

// A unit cube from (0,0,0) to (1,1,1) as six counter-clockwise quads.
const char* kCubePoints = "0 0 0, 1 0 0, 1 1 0, 0 1 0, 0 0 1, 1 0 1, 1 1 1, 0 1 1";
const char* kCubeFaces = "0,3,2,1,-1, 4,5,6,7,-1, 0,1,5,4,-1, 2,3,7,6,-1, 0,4,7,3,-1, 1,2,6,5,-1";

}  // namespace

// KiCad's VRML exporter: Transform > Shape with DEF'd materials reused by USE, creaseAngle
// 0.5, coordIndex before coord.
TEST(VrmlLoader, KicadStyleModel) {
  std::string text = std::string(R"(#VRML V2.0 utf8
WorldInfo { title "kicad-style part" info [ "exported by a KiCad-like tool" ] }
Transform {
children [
Shape {
    appearance Appearance {material DEF PIN-01 Material {
        ambientIntensity 0.271
        diffuseColor 0.2 0.4 0.9
        specularColor 0.4 0.4 0.4
        emissiveColor 0.0 0.0 0.0
        transparency 0.0
        shininess 0.7
        }
    }
geometry IndexedFaceSet {
        creaseAngle 0.50
        coordIndex [)") +
                     kCubeFaces + R"(]
        coord Coordinate { point [)" +
                     kCubePoints + R"(]}
}}
Shape {
geometry IndexedFaceSet {
        creaseAngle 0.50
        coordIndex [0,1,2,-1]
        coord Coordinate { point [2 0 0, 3 0 0, 3 1 0]}
}
    appearance Appearance{material USE PIN-01 }
}
]
}
)";
  Mesh m = load_text(text);
  EXPECT_EQ(m.triangle_count(), 13u);
  expect_bounds(m, {0, 0, 0}, {3, 1, 1});
  // diffuse (0.2, 0.4, 0.9): NIR reflectivity is the mean, 0.5, on every triangle.
  for (float r : m.triangle_reflectivity) EXPECT_FLOAT_EQ(r, 0.5f);
  ASSERT_FALSE(m.materials.empty());
  EXPECT_EQ(m.materials[m.triangle_material[0]].name, "PIN-01");
  // specularColor 0.4 and shininess 0.7 (Phong exponent 128 x 0.7), for material = "model".
  EXPECT_NEAR(m.materials[m.triangle_material[0]].specular, 0.4f, 1e-6f);
  EXPECT_NEAR(m.materials[m.triangle_material[0]].roughness, std::sqrt(2.0f / (128 * 0.7f + 2)), 1e-6f);
  EXPECT_NEAR(area(m), 6.0 + 0.5, 1e-5);
  // creaseAngle 0.5 rad < 90 degrees: cube corners keep their face normals.
  for (size_t i = 0; i < 12; ++i) {
    Eigen::Vector3f f = m.face_normal(i);
    for (uint32_t v : m.triangles[i])
      EXPECT_NEAR(f.dot(Eigen::Vector3f(m.normals[v].x, m.normals[v].y, m.normals[v].z)), 1.0f, 1e-5);
  }
}

// Blender's exporter: DEF'd Transform with rotation and scale, per-face normals.
TEST(VrmlLoader, BlenderStyleTransformsAreApplied) {
  std::string text = std::string(R"(#VRML V2.0 utf8
#modeled using blender3d http://blender.org
DEF OB_Cube Transform {
  translation 1.0 2.0 3.0
  rotation 0.0 0.0 1.0 1.5707963
  scale 2.0 3.0 4.0
  children [
    DEF ME_Cube Group {
      children [
        Shape {
          appearance Appearance { material DEF MA_Material Material { diffuseColor 0.8 0.1 0.0 } }
          geometry IndexedFaceSet {
            solid TRUE
            coord DEF coords_ME_Cube Coordinate { point [ )") +
                     kCubePoints + R"( ] }
            coordIndex [ )" +
                     kCubeFaces + R"( ]
          }
        }
      ]
    }
  ]
}
)";
  Mesh m = load_text(text);
  EXPECT_EQ(m.triangle_count(), 12u);
  // p' = T + R_z(90) S p: S maps the cube to [0,2]x[0,3]x[0,4]; R_z(90) maps (x, y) to (-y, x).
  expect_bounds(m, {1 - 3, 2 + 0, 3 + 0}, {1 + 0, 2 + 2, 3 + 4}, 1e-5f);
  EXPECT_FLOAT_EQ(m.triangle_reflectivity[0], 0.3f);
  EXPECT_NEAR(area(m), 2 * (2 * 3 + 3 * 4 + 2 * 4), 1e-4);
}

// 3ds Max's exporter: the same DEF'd IndexedFaceSet USE'd under two transforms.
TEST(VrmlLoader, DefUseGeometryIsInstancedTwice) {
  Mesh m = load_text(R"(#VRML V2.0 utf8
DEF Box01 Transform {
  translation -2 0 0
  children [ Shape {
    appearance Appearance { material Material { diffuseColor 0.5 0.5 0.5 } }
    geometry DEF Box01-FACES IndexedFaceSet {
      ccw TRUE solid TRUE
      coord DEF Box01-COORD Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }
      coordIndex [ 0, 1, 2, 3, -1 ]
    } } ]
}
DEF Box02 Transform { translation 2 0 0 children [ Shape { geometry USE Box01-FACES } ] }
)");
  EXPECT_EQ(m.triangle_count(), 4u);
  expect_bounds(m, {-2, 0, 0}, {3, 1, 0});
  // A Shape without Material gets VRML97's default diffuse 0.8.
  EXPECT_FLOAT_EQ(m.triangle_reflectivity[0], 0.5f);
  EXPECT_FLOAT_EQ(m.triangle_reflectivity[3], 0.8f);
}

TEST(VrmlLoader, CcwFalseFlipsTheFront) {
  // Listed clockwise seen from +z.
  const char* square = "coord Coordinate { point [ 0 0 0, 0 1 0, 1 1 0, 1 0 0 ] } coordIndex [ 0, 1, 2, 3, -1 ]";
  Mesh cw = load_text(std::string("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { ccw FALSE ") + square + " } }\n");
  Mesh ccw = load_text(std::string("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { ccw TRUE ") + square + " } }\n");
  ASSERT_EQ(cw.triangle_count(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(cw.face_normal(i).z(), 1.0f, 1e-6) << "ccw FALSE: the clockwise side (+z) is the front";
    EXPECT_NEAR(ccw.face_normal(i).z(), -1.0f, 1e-6);
  }
  // With creaseAngle the generated vertex normals follow the front too.
  Mesh smooth = load_text(std::string("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { ccw FALSE creaseAngle 1 ") +
                          square + " } }\n");
  for (const Vec3f& n : smooth.normals) EXPECT_NEAR(n.z, 1.0f, 1e-6);
}

TEST(VrmlLoader, NonConvexPolygonIsEarClipped) {
  // An L of area 3: a fan from vertex 0 would cover the notch.
  Mesh m = load_text(R"(#VRML V2.0 utf8
Shape { geometry IndexedFaceSet { convex FALSE
  coord Coordinate { point [ 0 0 0, 2 0 0, 2 1 0, 1 1 0, 1 2 0, 0 2 0 ] }
  coordIndex [ 0, 1, 2, 3, 4, 5, -1 ] } }
)");
  EXPECT_EQ(m.triangle_count(), 4u);
  EXPECT_NEAR(area(m), 3.0, 1e-6);
  for (size_t i = 0; i < m.triangle_count(); ++i) {
    EXPECT_NEAR(m.face_normal(i).z(), 1.0f, 1e-6);
    const auto& t = m.triangles[i];
    float cx = (m.positions[t[0]].x + m.positions[t[1]].x + m.positions[t[2]].x) / 3;
    float cy = (m.positions[t[0]].y + m.positions[t[1]].y + m.positions[t[2]].y) / 3;
    EXPECT_FALSE(cx > 1 && cy > 1) << "a triangle covers the notch";
  }
}

TEST(VrmlLoader, CreaseAngleSmoothsAndExplicitNormalsAreKept) {
  std::string cube = std::string("coord Coordinate { point [") + kCubePoints + "] } coordIndex [" + kCubeFaces + "]";
  Mesh smooth = load_text("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { creaseAngle 3.14 " + cube + " } }\n");
  // Every corner averages its three faces: the normal points along the cube's diagonal.
  for (size_t i = 0; i < smooth.positions.size(); ++i) {
    const Vec3f& p = smooth.positions[i];
    Eigen::Vector3f expected = Eigen::Vector3f(p.x - 0.5f, p.y - 0.5f, p.z - 0.5f).normalized();
    EXPECT_NEAR(expected.dot(Eigen::Vector3f(smooth.normals[i].x, smooth.normals[i].y, smooth.normals[i].z)), 1.0f,
                1e-5);
  }
  Mesh given = load_text(R"(#VRML V2.0 utf8
Shape { geometry IndexedFaceSet {
  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0 ] } coordIndex [ 0, 1, 2, -1 ]
  normal Normal { vector [ 0 0.6 0.8 ] } normalPerVertex FALSE normalIndex [ 0 ] } }
)");
  for (const Vec3f& n : given.normals) {
    EXPECT_NEAR(n.y, 0.6f, 1e-6);
    EXPECT_NEAR(n.z, 0.8f, 1e-6);
  }
}

TEST(VrmlLoader, ColoursGiveReflectivity) {
  Mesh per_face = load_text(R"(#VRML V2.0 utf8
Shape { geometry IndexedFaceSet {
  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }
  coordIndex [ 0, 1, 2, -1, 0, 2, 3, -1 ]
  colorPerVertex FALSE color Color { color [ 1 1 1, 0.3 0 0 ] } } }
)");
  ASSERT_EQ(per_face.triangle_count(), 2u);
  EXPECT_FLOAT_EQ(per_face.triangle_reflectivity[0], 1.0f);
  EXPECT_FLOAT_EQ(per_face.triangle_reflectivity[1], 0.1f);
  Mesh per_vertex = load_text(R"(#VRML V2.0 utf8
Shape { geometry IndexedFaceSet {
  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0 ] } coordIndex [ 0, 1, 2, -1 ]
  color Color { color [ 0 0 0, 0.6 0.6 0.6 ] } colorIndex [ 1, 1, 0, -1 ] } }
)");
  EXPECT_FLOAT_EQ(per_vertex.triangle_reflectivity[0], 0.4f);
}

TEST(VrmlLoader, PrimitivesUnderTransforms) {
  Mesh m = load_text(R"(#VRML V2.0 utf8
Transform { scale 1 2 1 children Shape { geometry Box { size 1 1 1 } } }
Transform { translation 5 0 0 children Shape { geometry Sphere { radius 0.5 } } }
Transform { translation 0 0 5 children Shape { geometry Cylinder { } } }
Transform { translation 0 0 -5 children Shape { geometry Cone { bottomRadius 0.5 height 3 } } }
)");
  expect_bounds(m, {-1, -1.5, -5.5}, {5.5, 1.5, 6}, 2e-3f);
  // The sphere's vertices lie on its surface; its facets within the tolerance of shapes.h.
  Mesh sphere = load_text("#VRML V2.0 utf8\nShape { geometry Sphere { radius 2 } }\n");
  double worst = 0;
  for (const auto& t : sphere.triangles) {
    Eigen::Vector3f c(0, 0, 0);
    for (uint32_t v : t)
      c += Eigen::Vector3f(sphere.positions[v].x, sphere.positions[v].y, sphere.positions[v].z) / 3.0f;
    worst = std::max(worst, std::abs(c.norm() - 2.0) / 2.0);
  }
  EXPECT_LT(worst, 0.005);
}

TEST(VrmlLoader, ElevationGridAndExtrusion) {
  Mesh grid = load_text(R"(#VRML V2.0 utf8
Shape { geometry ElevationGrid { xDimension 3 zDimension 2 xSpacing 0.5 zSpacing 0.5
  height [ 0 0.1 0.2, 0.3 0.4 0.5 ] } }
)");
  EXPECT_EQ(grid.triangle_count(), 4u);
  expect_bounds(grid, {0, 0, 0}, {1, 0.5f, 0.5f});
  // A heightless grid is flat: all normals +y (ccw TRUE: the top is the front).
  Mesh flat =
      load_text("#VRML V2.0 utf8\nShape { geometry ElevationGrid { xDimension 2 zDimension 2 height [0 0 0 0] } }\n");
  for (size_t i = 0; i < flat.triangle_count(); ++i) EXPECT_NEAR(flat.face_normal(i).y(), 1.0f, 1e-6);
  Mesh flipped = load_text(
      "#VRML V2.0 utf8\nShape { geometry ElevationGrid { ccw FALSE xDimension 2 zDimension 2 height [0 0 0 0] } }\n");
  for (size_t i = 0; i < flipped.triangle_count(); ++i) EXPECT_NEAR(flipped.face_normal(i).y(), -1.0f, 1e-6);

  // The default cross-section is the square [-1, 1]^2; a straight spine from y = 0 to 1.
  Mesh extrusion = load_text("#VRML V2.0 utf8\nShape { geometry Extrusion { spine [ 0 0 0, 0 1 0 ] } }\n");
  expect_bounds(extrusion, {-1, 0, -1}, {1, 1, 1});
  EXPECT_NEAR(area(extrusion), 4 * 2 + 2 * 4, 1e-4);  // four sides of 2 x 1, two caps of 2 x 2
}

TEST(VrmlLoader, SwitchLodBillboardAndProto) {
  Mesh sw = load_text(R"(#VRML V2.0 utf8
Switch { whichChoice 1 choice [
  Shape { geometry Box { size 1 1 1 } }
  Shape { geometry Box { size 3 3 3 } } ] }
Switch { whichChoice -1 choice [ Shape { geometry Box { size 9 9 9 } } ] }
)");
  expect_bounds(sw, {-1.5, -1.5, -1.5}, {1.5, 1.5, 1.5});

  Mesh lod = load_text(R"(#VRML V2.0 utf8
LOD { range [ 10 ] level [
  Shape { geometry Box { size 2 2 2 } }
  Shape { geometry Box { size 0.5 0.5 0.5 } } ] }
)");
  expect_bounds(lod, {-1, -1, -1}, {1, 1, 1});  // the most detailed level

  Mesh billboard = load_text("#VRML V2.0 utf8\nBillboard { children Shape { geometry Box { size 1 2 3 } } }\n");
  EXPECT_EQ(billboard.triangle_count(), 12u);
  expect_bounds(billboard, {-0.5, -1, -1.5}, {0.5, 1, 1.5});  // children as modelled, unrotated

  Mesh proto = load_text(R"(#VRML V2.0 utf8
PROTO Post [ field SFFloat postHeight 1.0 field SFColor postColor 0.9 0.9 0.9 ] {
  Shape {
    appearance Appearance { material Material { diffuseColor IS postColor } }
    geometry Cylinder { height IS postHeight radius 0.1 }
  }
}
Transform { translation 1 0 0 children Post { postHeight 4.0 postColor 0.3 0.3 0.3 } }
)");
  expect_bounds(proto, {0.9f, -2, -0.1f}, {1.1f, 2, 0.1f}, 1e-4f);
  EXPECT_NEAR(proto.triangle_reflectivity[0], 0.3f, 1e-6);
}

TEST(VrmlLoader, GroupingNodesAndVrml1) {
  Mesh groups = load_text(R"(#VRML V2.0 utf8
Anchor { url "http://example.org" children Shape { geometry Box { size 1 1 1 } } }
Collision { collide FALSE children Transform { translation 0 5 0 children Shape { geometry Box { size 1 1 1 } } } }
)");
  EXPECT_EQ(groups.triangle_count(), 24u);
  expect_bounds(groups, {-0.5, -0.5, -0.5}, {0.5, 5.5, 0.5});
  // VRML 1.0 goes through Coin's own tessellation.
  Mesh v1 = load_text(
      "#VRML V1.0 ascii\nSeparator { Translation { translation 1 0 0 } Cube { width 2 height 4 depth 6 } }\n");
  EXPECT_EQ(v1.triangle_count(), 12u);
  expect_bounds(v1, {0, -2, -3}, {2, 2, 3});
}

TEST(VrmlLoader, InlineWithRelativeUrl) {
  test::TempDir dir;
  dir.write("parts/leg.wrl", "#VRML V2.0 utf8\nShape { geometry Box { size 1 1 1 } }\n");
  std::string main = dir.write("scene.wrl", R"(#VRML V2.0 utf8
Transform { translation 0 3 0 children Inline { url "parts/leg.wrl" } }
)");
  Mesh m = load_vrml(main);
  expect_bounds(m, {-0.5, 2.5, -0.5}, {0.5, 3.5, 0.5});

  std::string broken = dir.write("broken.wrl", "#VRML V2.0 utf8\nInline { url \"parts/missing.wrl\" }\n");
  std::string e = test::input_error_of([&] { load_vrml(broken); });
  EXPECT_THAT(e, HasSubstr("parts/missing.wrl"));
  EXPECT_THAT(e, HasSubstr("cannot be read"));
}

TEST(VrmlLoader, GzippedFileReadsLikePlain) {
  test::TempDir dir;
  std::string text = std::string("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [") +
                     kCubePoints + "] } coordIndex [" + kCubeFaces + "] } }\n";
  std::string path = dir.path() + "/cube.wrz";
  gzFile f = gzopen(path.c_str(), "wb");
  gzwrite(f, text.data(), unsigned(text.size()));
  gzclose(f);
  Mesh gz = load_mesh(path);
  Mesh plain = load_mesh(dir.write("cube.wrl", text));
  EXPECT_EQ(gz.triangle_count(), 12u);
  EXPECT_EQ(gz.triangle_count(), plain.triangle_count());
}

TEST(VrmlLoader, BadFilesGiveClearErrors) {
  test::TempDir dir;
  EXPECT_THAT(test::input_error_of([&] { load_vrml(dir.path() + "/nope.wrl"); }), HasSubstr("no such file"));
  EXPECT_THAT(test::input_error_of([&] {
                load_vrml(dir.write("junk.wrl",
                                    "\x7f"
                                    "ELF garbage \x01\x02"));
              }),
              HasSubstr("not a VRML97 file"));
  // Box size needs three numbers; Coin reports the line.
  std::string e = test::input_error_of(
      [&] { load_vrml(dir.write("syntax.wrl", "#VRML V2.0 utf8\nShape {\n  geometry Box { size 1 1 }\n}\n")); });
  EXPECT_THAT(e, HasSubstr("syntax.wrl:"));
  EXPECT_THAT(e, HasSubstr("cannot read VRML"));
  EXPECT_THAT(test::input_error_of([&] { load_vrml(dir.write("empty.wrl", "#VRML V2.0 utf8\nWorldInfo { }\n")); }),
              HasSubstr("no surface geometry"));
  EXPECT_THAT(test::input_error_of([&] {
                load_vrml(dir.write("extern.wrl",
                                    "#VRML V2.0 utf8\nEXTERNPROTO Thing [ ] \"nowhere/thing.wrl#Thing\"\n"
                                    "Thing { }\n"));
              }),
              HasSubstr("cannot read VRML"));
  EXPECT_THAT(test::input_error_of([&] {
                load_vrml(dir.write("range.wrl",
                                    "#VRML V2.0 utf8\nShape { geometry DEF Tri IndexedFaceSet {\n"
                                    "coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0 ] } coordIndex [ 0, 1, 7 ] } }\n"));
              }),
              HasSubstr("IndexedFaceSet 'Tri': coordIndex[2] = 7 but the Coordinate node has 3 points"));
  std::string truncated = dir.write("truncated.wrl", "#VRML V2.0 utf8\nTransform { children [ Shape { geometry Box {");
  EXPECT_THAT(test::input_error_of([&] { load_vrml(truncated); }), HasSubstr("truncated.wrl"));
}

#include "../src/import/polygon_triangulation.h"

// Ear clipping of a concave face: n - 2 triangles, turning the polygon's way, that cover
// exactly its area (an L of three unit squares, given with its reflex corner first).
TEST(PolygonTriangulation, AConcaveFaceIsCoveredByNMinusTwoTrianglesOfItsArea) {
  const std::vector<Eigen::Vector3f> points = {{1, 1, 0}, {1, 2, 0}, {0, 2, 0}, {0, 0, 0}, {2, 0, 0}, {2, 1, 0}};
  const std::vector<int> polygon = {0, 1, 2, 3, 4, 5};
  std::vector<std::array<int, 3>> triangles;
  tof::triangulate_polygon(polygon, points, false, triangles);
  ASSERT_EQ(triangles.size(), 4u);
  double area = 0;
  for (const auto& t : triangles) {
    const Eigen::Vector3f a = points[size_t(polygon[size_t(t[0])])], b = points[size_t(polygon[size_t(t[1])])],
                          c = points[size_t(polygon[size_t(t[2])])];
    const float z = (b - a).cross(c - a).z();
    EXPECT_GT(z, 0.0f) << "every triangle turns the polygon's way (counter-clockwise here)";
    area += 0.5 * std::abs(z);
  }
  EXPECT_NEAR(area, 3.0, 1e-6);
  // Convex (or declared so): a fan from the first corner.
  std::vector<std::array<int, 3>> fan;
  tof::triangulate_polygon({0, 1, 2, 3}, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, true, fan);
  EXPECT_EQ(fan, (std::vector<std::array<int, 3>>{{0, 1, 2}, {0, 2, 3}}));
}
