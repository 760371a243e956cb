// Mesh formats through Assimp. The files are written by Assimp's own exporters (a different
// code path from its importers) from a box whose corners and colour are known here, plus a
// hand-written OFF file; the loaded mesh is compared with the box, not with earlier output.
#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_util.h"
#include "tof/import/model_loader.h"

using namespace tof;
using ::testing::HasSubstr;

namespace {

// The box [1, 2] x [0, 2] x [-3, 0] as 12 outward triangles; diffuse (0.9, 0.6, 0.3).
aiScene* make_box_scene(const aiMatrix4x4& node_transform = aiMatrix4x4()) {
  const float lo[3] = {1, 0, -3}, hi[3] = {2, 2, 0};
  auto* scene = new aiScene();
  scene->mRootNode = new aiNode("root");
  auto* child = new aiNode("box");
  child->mTransformation = node_transform;
  child->mParent = scene->mRootNode;
  scene->mRootNode->addChildren(1, &child);
  child->mNumMeshes = 1;
  child->mMeshes = new unsigned[1]{0};

  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial*[1];
  scene->mMaterials[0] = new aiMaterial();
  aiColor4D diffuse(0.9f, 0.6f, 0.3f, 1.0f);
  aiString name("clay");
  scene->mMaterials[0]->AddProperty(&diffuse, 1, AI_MATKEY_COLOR_DIFFUSE);
  scene->mMaterials[0]->AddProperty(&name, AI_MATKEY_NAME);

  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh*[1];
  auto* mesh = scene->mMeshes[0] = new aiMesh();
  mesh->mMaterialIndex = 0;
  mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  mesh->mNumVertices = 8;
  mesh->mVertices = new aiVector3D[8];
  for (int i = 0; i < 8; ++i)
    mesh->mVertices[i] = aiVector3D(i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]);
  const unsigned faces[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  mesh->mNumFaces = 12;
  mesh->mFaces = new aiFace[12];
  for (int f = 0; f < 12; ++f) {
    mesh->mFaces[f].mNumIndices = 3;
    mesh->mFaces[f].mIndices = new unsigned[3]{faces[f][0], faces[f][1], faces[f][2]};
  }
  return scene;
}

void expect_box(const Mesh& m, const std::string& format, Eigen::Vector3f offset = {0, 0, 0}) {
  EXPECT_EQ(m.triangle_count(), 12u) << format;
  auto [lo, hi] = m.bounds();
  Eigen::Vector3f want_lo = Eigen::Vector3f(1, 0, -3) + offset, want_hi = Eigen::Vector3f(2, 2, 0) + offset;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(lo[i], want_lo[i], 1e-4) << format << " min[" << i << "]";
    EXPECT_NEAR(hi[i], want_hi[i], 1e-4) << format << " max[" << i << "]";
  }
  // Every face points away from the box centre.
  Eigen::Vector3f centre = (want_lo + want_hi) / 2;
  for (size_t i = 0; i < m.triangle_count(); ++i) {
    const auto& t = m.triangles[i];
    Eigen::Vector3f c(0, 0, 0);
    for (uint32_t v : t) c += Eigen::Vector3f(m.positions[v].x, m.positions[v].y, m.positions[v].z) / 3.0f;
    EXPECT_GT(m.face_normal(i).dot(c - centre), 0.0f) << format << " triangle " << i;
  }
}

// A binary FBX 7.4 writer, just enough for one mesh with a material: what Blender and the
// FBX SDK write, node for node. (Assimp 5.2's own binary FBX exporter pads records wrongly,
// assimp/assimp#4686, so its output cannot stand in for real files.)
class FbxNode {
 public:
  explicit FbxNode(std::string name) : name_(std::move(name)) {}
  FbxNode& str(const std::string& v) { return prop('S', u32(v.size()) + v); }
  FbxNode& i64(int64_t v) { return prop('L', raw(v)); }
  FbxNode& i32(int32_t v) { return prop('I', raw(v)); }
  FbxNode& f64(double v) { return prop('D', raw(v)); }
  FbxNode& f64s(const std::vector<double>& v) { return array('d', v); }
  FbxNode& i32s(const std::vector<int32_t>& v) { return array('i', v); }
  FbxNode& child(FbxNode c) {
    children_.push_back(std::move(c));
    return *this;
  }
  void write(std::string& out) const {
    const size_t start = out.size();
    out += u32(0) + u32(uint32_t(props_.size())) + u32(uint32_t(prop_bytes())) + char(name_.size()) + name_;
    for (const auto& p : props_) out += p;
    if (!children_.empty()) {
      for (const auto& c : children_) c.write(out);
      out.append(13, '\0');  // end of the nested list
    }
    const std::string end = u32(uint32_t(out.size()));
    out.replace(start, 4, end);
  }

 private:
  template <class T>
  static std::string raw(T v) {
    return std::string(reinterpret_cast<const char*>(&v), sizeof v);
  }
  static std::string u32(uint32_t v) { return raw(v); }
  template <class T>
  FbxNode& array(char type, const std::vector<T>& v) {
    std::string data(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    return prop(type, u32(uint32_t(v.size())) + u32(0) + u32(uint32_t(data.size())) + data);
  }
  FbxNode& prop(char type, const std::string& payload) {
    props_.push_back(std::string(1, type) + payload);
    return *this;
  }
  size_t prop_bytes() const {
    size_t n = 0;
    for (const auto& p : props_) n += p.size();
    return n;
  }
  std::string name_;
  std::vector<std::string> props_;
  std::vector<FbxNode> children_;
};

// The test box as a binary FBX: quads, a DiffuseColor material, the usual connections.
std::string binary_fbx_box() {
  std::vector<double> vertices;
  for (int i = 0; i < 8; ++i) {
    vertices.push_back(i & 1 ? 2 : 1);
    vertices.push_back(i & 2 ? 2 : 0);
    vertices.push_back(i & 4 ? 0 : -3);
  }
  // Quads; the last index of each polygon is stored as -(index + 1).
  std::vector<int32_t> polygons = {0, 2, 3, ~1, 4, 5, 7, ~6, 0, 1, 5, ~4, 2, 6, 7, ~3, 0, 4, 6, ~2, 1, 3, 7, ~5};
  FbxNode geometry("Geometry");
  geometry.i64(1001).str(std::string("Box\0\x01Geometry", 13)).str("Mesh");
  geometry.child(FbxNode("Vertices").f64s(vertices)).child(FbxNode("PolygonVertexIndex").i32s(polygons));
  geometry.child(FbxNode("LayerElementMaterial")
                     .i32(0)
                     .child(FbxNode("Version").i32(101))
                     .child(FbxNode("Name").str(""))
                     .child(FbxNode("MappingInformationType").str("AllSame"))
                     .child(FbxNode("ReferenceInformationType").str("IndexToDirect"))
                     .child(FbxNode("Materials").i32s({0})));
  geometry.child(FbxNode("Layer")
                     .i32(0)
                     .child(FbxNode("Version").i32(100))
                     .child(FbxNode("LayerElement")
                                .child(FbxNode("Type").str("LayerElementMaterial"))
                                .child(FbxNode("TypedIndex").i32(0))));
  FbxNode model("Model");
  model.i64(1002).str(std::string("Box\0\x01Model", 10)).str("Mesh").child(FbxNode("Version").i32(232));
  FbxNode material("Material");
  material.i64(1003).str(std::string("clay\0\x01Material", 14)).str("");
  material.child(FbxNode("ShadingModel").str("lambert"));
  material.child(FbxNode("Properties70")
                     .child(FbxNode("P").str("DiffuseColor").str("Color").str("").str("A").f64(0.9).f64(0.6).f64(0.3)));
  FbxNode objects("Objects");
  objects.child(geometry).child(model).child(material);
  FbxNode connections("Connections");
  connections.child(FbxNode("C").str("OO").i64(1001).i64(1002))
      .child(FbxNode("C").str("OO").i64(1002).i64(0))
      .child(FbxNode("C").str("OO").i64(1003).i64(1002));
  FbxNode header("FBXHeaderExtension");
  header.child(FbxNode("FBXHeaderVersion").i32(1003)).child(FbxNode("FBXVersion").i32(7400));

  std::string out("Kaydara FBX Binary  \0\x1a\0", 23);
  const uint32_t version = 7400;
  out.append(reinterpret_cast<const char*>(&version), 4);
  header.write(out);
  objects.write(out);
  connections.write(out);
  out.append(13, '\0');   // end of the top-level list
  out.append(160, '\0');  // room for the footer some readers look for
  return out;
}

struct Exported {
  const char* format_id;
  const char* extension;
  bool keeps_material;
};

}  // namespace

TEST(AssimpLoader, FormatsWrittenByOtherExporters) {
  const Exported formats[] = {
      {"obj", "obj", true},   {"ply", "ply", false},   {"plyb", "ply", false}, {"stl", "stl", false},
      {"stlb", "stl", false}, {"gltf2", "gltf", true}, {"glb2", "glb", true},  {"collada", "dae", true},
      {"fbxa", "fbx", true},  {"x3d", "x3d", false},
  };
  test::TempDir dir;
  Assimp::Exporter exporter;
  std::unique_ptr<aiScene> scene(make_box_scene());
  for (const auto& f : formats) {
    std::string path = dir.path() + "/box_" + f.format_id + "." + f.extension;
    ASSERT_EQ(exporter.Export(scene.get(), f.format_id, path), AI_SUCCESS)
        << f.format_id << ": " << exporter.GetErrorString();
    Mesh m = load_mesh(path);
    expect_box(m, f.format_id);
    if (f.keeps_material) {
      // mean(0.9, 0.6, 0.3) = 0.6
      for (float r : m.triangle_reflectivity) EXPECT_NEAR(r, 0.6f, 1e-3) << f.format_id;
    }
  }
}

TEST(AssimpLoader, NodeTransformsAreApplied) {
  aiMatrix4x4 translate;
  aiMatrix4x4::Translation(aiVector3D(10, 20, 30), translate);
  std::unique_ptr<aiScene> scene(make_box_scene(translate));
  test::TempDir dir;
  Assimp::Exporter exporter;
  for (const char* format : {"gltf2", "collada"}) {
    std::string path = dir.path() + "/moved." + (std::string(format) == "gltf2" ? "gltf" : "dae");
    ASSERT_EQ(exporter.Export(scene.get(), format, path), AI_SUCCESS) << exporter.GetErrorString();
    expect_box(load_mesh(path), format, {10, 20, 30});
  }
}

TEST(AssimpLoader, BinaryFbxAsOtherToolsWriteIt) {
  test::TempDir dir;
  Mesh m = load_mesh(dir.write("box.fbx", binary_fbx_box()));
  expect_box(m, "binary fbx");
  for (float r : m.triangle_reflectivity) EXPECT_NEAR(r, 0.6f, 1e-6);
}

TEST(AssimpLoader, HandWrittenOff) {
  test::TempDir dir;
  // The same box in Object File Format, quads.
  std::string path = dir.write("box.off", R"(OFF
8 6 0
1 0 -3
2 0 -3
1 2 -3
2 2 -3
1 0 0
2 0 0
1 2 0
2 2 0
4 0 2 3 1
4 4 5 7 6
4 0 1 5 4
4 2 6 7 3
4 0 4 6 2
4 1 3 7 5
)");
  expect_box(load_mesh(path), "off");
}

TEST(AssimpLoader, BadFilesGiveClearErrors) {
  test::TempDir dir;
  EXPECT_THAT(test::input_error_of([&] { load_mesh(dir.write("garbage.ply", "ply\nthis is not a ply header\n")); }),
              HasSubstr("cannot read model"));
  EXPECT_THAT(test::input_error_of([&] { load_mesh(dir.write("random.obj", std::string("\x01\x02\x03\xff", 4))); }),
              HasSubstr("random.obj"));
  EXPECT_THAT(test::input_error_of([&] { load_mesh(dir.write("thing.xyzzy", "data")); }),
              HasSubstr("unsupported model format '.xyzzy'"));
  EXPECT_THAT(test::input_error_of([&] { load_mesh(dir.write("empty.obj", "# nothing\n")); }), HasSubstr("empty.obj"));
  EXPECT_THAT(test::input_error_of([&] { load_mesh(dir.write("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n")); }),
              HasSubstr("lines.obj"));
  EXPECT_THAT(test::input_error_of([&] { load_mesh(dir.path()); }), HasSubstr("directory"));
}

// What a file says about specular reflection (used by material = "model"): glTF's
// metallic-roughness and OBJ's Ks / Ns, by the documented mapping.
TEST(AssimpLoader, SpecularMaterialsAreRead) {
  test::TempDir dir;
  std::unique_ptr<aiScene> scene(make_box_scene());
  const float metallic = 0.25f, roughness = 0.5f;
  scene->mMaterials[0]->AddProperty(&metallic, 1, AI_MATKEY_METALLIC_FACTOR);
  scene->mMaterials[0]->AddProperty(&roughness, 1, AI_MATKEY_ROUGHNESS_FACTOR);
  Assimp::Exporter exporter;
  const std::string gltf = dir.path() + "/glossy.gltf";
  ASSERT_EQ(exporter.Export(scene.get(), "gltf2", gltf), AI_SUCCESS) << exporter.GetErrorString();
  Mesh m = load_mesh(gltf);
  const Material& clay = m.materials[m.triangle_material[0]];
  EXPECT_EQ(clay.name, "clay");
  EXPECT_NEAR(clay.specular, 0.04f * 0.75f + 0.25f * 0.6f, 1e-4f);  // 0.6: the base colour's mean
  EXPECT_NEAR(clay.roughness, 0.25f, 1e-5f);                        // alpha = roughness^2
  EXPECT_NEAR(clay.diffuse_weight, 0.75f, 1e-6f);

  dir.write("shiny.mtl", "newmtl shiny\nKd 0.5 0.5 0.5\nKs 0.3 0.3 0.3\nNs 98\n");
  const std::string obj =
      dir.write("shiny.obj", "mtllib shiny.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl shiny\nf 1 2 3\n");
  m = load_mesh(obj);
  bool found = false;
  for (const Material& material : m.materials)
    if (material.name == "shiny") {
      found = true;
      EXPECT_NEAR(material.specular, 0.3f, 1e-5f);
      EXPECT_NEAR(material.roughness, std::sqrt(2.0f / 100.0f), 1e-5f);
      EXPECT_EQ(material.diffuse_weight, 1.0f);
    }
  EXPECT_TRUE(found);
  dir.write("matte.mtl", "newmtl matte\nKd 0.5 0.5 0.5\n");
  m = load_mesh(dir.write("matte.obj", "mtllib matte.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl matte\nf 1 2 3\n"));
  for (const Material& material : m.materials) EXPECT_LT(material.specular, 0.0f) << material.name << ": says nothing";
}
