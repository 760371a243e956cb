#include "tof/render/embree_renderer.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "tof/core/error.h"
#include "tof/render/embree_device.h"

namespace tof {

// One instance per object, posed for one time: the top level holds instances only, so
// posing is an instance-transform update plus a top-level build over a handful of boxes.
struct EmbreePosedScene final : PosedScene {
  struct Instance {
    const Mesh* mesh;
    int32_t object_id;
    Eigen::Matrix3f normal_to_world;  // inverse transpose of the linear part
    std::optional<float> nir_reflectivity;
  };
  RTCScene top = nullptr;
  std::vector<Instance> instances;
  ~EmbreePosedScene() override {
    if (top) rtcReleaseScene(top);
  }
};

struct EmbreeRenderer::Impl {
  // One Embree instance: an object's static mesh, or one animated part of its model.
  struct Object {
    const Mesh* mesh;
    RTCScene mesh_scene;
    int32_t object_id;
    const PoseTrack* track;
    const ModelAnimation* animation;  // with `part`: the part's frame inside the model
    int part = -1;
    std::optional<float> nir_reflectivity;
  };
  std::vector<std::shared_ptr<const Model>> models;  // keeps meshes, tracks and animations alive
  std::vector<PoseTrack> tracks;
  std::map<const Mesh*, RTCScene> mesh_scenes;
  std::vector<Object> objects;
  std::shared_ptr<const EmbreePosedScene> static_scene;  // when nothing moves

  ~Impl() {
    static_scene.reset();
    for (auto& [mesh, s] : mesh_scenes) rtcReleaseScene(s);
  }

  static void throw_if_failed(RTCDevice device, const char* what) {
    if (RTCError e = rtcGetDeviceError(device); e != RTC_ERROR_NONE)
      throw RuntimeError(e == RTC_ERROR_OUT_OF_MEMORY ? std::string("Embree ran out of memory building ") + what
                                                      : std::string("Embree could not build ") + what + " (error " +
                                                            std::to_string(int(e)) + ")");
  }

  RTCScene build_mesh_scene(const Mesh& mesh) {
    RTCDevice device = embree_device();
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 sizeof(Vec3f), mesh.positions.size()));
    auto* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(uint32_t), mesh.triangles.size()));
    if (!vertices || !indices) {
      rtcReleaseGeometry(geometry);
      throw RuntimeError("Embree could not allocate the geometry buffers (out of memory?)");
    }
    std::memcpy(vertices, mesh.positions.data(), mesh.positions.size() * sizeof(Vec3f));
    std::memcpy(indices, mesh.triangles.data(), mesh.triangles.size() * 3 * sizeof(uint32_t));
    rtcCommitGeometry(geometry);
    RTCScene scene = rtcNewScene(device);
    rtcAttachGeometryByID(scene, geometry, 0);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
      rtcReleaseScene(scene);
      throw_if_failed(device, "a mesh");
    }
    return scene;
  }

  std::shared_ptr<const EmbreePosedScene> build_posed(double time_s) const {
    RTCDevice device = embree_device();
    auto posed = std::make_shared<EmbreePosedScene>();
    posed->time_s = time_s;
    posed->top = rtcNewScene(device);
    // Each animated model's part frames, evaluated once per model for this time.
    std::map<const ModelAnimation*, std::vector<Eigen::Affine3d>> frames;
    for (const Object& object : objects)
      if (object.animation && !frames.count(object.animation)) frames[object.animation] = object.animation->part_frames(time_s);
    for (size_t i = 0; i < objects.size(); ++i) {
      const Object& object = objects[i];
      Eigen::Affine3d object_to_world = object.track->at(time_s).matrix();
      if (object.animation) object_to_world = object_to_world * frames[object.animation][size_t(object.part)];
      posed->instances.push_back({object.mesh, object.object_id,
                                  object_to_world.linear().inverse().transpose().cast<float>(), object.nir_reflectivity});
      RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(geometry, object.mesh_scene);
      Eigen::Matrix<float, 3, 4> xfm = object_to_world.matrix().topRows<3>().cast<float>();
      rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm.data());
      rtcCommitGeometry(geometry);
      rtcAttachGeometryByID(posed->top, geometry, static_cast<unsigned>(i));
      rtcReleaseGeometry(geometry);
    }
    rtcCommitScene(posed->top);
    throw_if_failed(device, "the scene");
    return posed;
  }
};

EmbreeRenderer::EmbreeRenderer(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  bool animated = false;
  impl_->tracks.reserve(scene.objects.size());  // Objects point into it
  for (size_t id = 0; id < scene.objects.size(); ++id) {
    const SceneObject& object = scene.objects[id];
    impl_->models.push_back(object.model);
    impl_->tracks.push_back(object.track);
    const PoseTrack* track = &impl_->tracks.back();
    auto add = [&](const Mesh& mesh, int part) {
      if (mesh.empty()) return;
      RTCScene& mesh_scene = impl_->mesh_scenes[&mesh];
      if (!mesh_scene) mesh_scene = impl_->build_mesh_scene(mesh);
      impl_->objects.push_back({&mesh, mesh_scene, int32_t(id), track,
                                part >= 0 ? object.model->animation.get() : nullptr, part, object.nir_reflectivity});
    };
    add(object.model->static_mesh, -1);
    for (size_t p = 0; p < object.model->parts.size(); ++p) add(object.model->parts[p], int(p));
    animated |= object.track.animated() || object.model->animation != nullptr;
  }
  if (!animated) impl_->static_scene = impl_->build_posed(0.0);
}

EmbreeRenderer::~EmbreeRenderer() = default;

std::shared_ptr<const PosedScene> EmbreeRenderer::pose(double time_s) const {
  if (impl_->static_scene) return impl_->static_scene;
  return impl_->build_posed(time_s);
}

void* EmbreeRenderer::embree_scene(const PosedScene& posed) { return static_cast<const EmbreePosedScene&>(posed).top; }

namespace {

constexpr int kPacket = 16;

// One packet's values per lane, structure of arrays, so that the arithmetic below runs as
// plain loops over 16 lanes that the compiler turns into SIMD (target_clones picks AVX-512 or
// AVX2 at run time). Only +, -, *, / and sqrt are used there, and floating-point contraction
// is off (-std=c++20), so every ISA gives the same bits.
struct alignas(64) Lanes {
  float x[kPacket], y[kPacket];  // chief ray through the pixel, OpenCV frame, z = 1
  float cos_axis[kPacket];
  float ox[kPacket], oy[kPacket], oz[kPacket], dx[kPacket], dy[kPacket], dz[kPacket];
  float path_offset[kPacket];
  float m[9][kPacket];                 // the hit instance's normal matrix, row-major
  float gx[kPacket], gy[kPacket], gz[kPacket];  // geometric normal, object space -> world
  float sx[kPacket], sy[kPacket], sz[kPacket];  // shading normal, object space -> world
  float px[kPacket], py[kPacket], pz[kPacket];
  float depth[kPacket];
  float facing[kPacket];  // -1 where the normals were turned towards the ray
};

// Unit chief rays from (x, y, 1), rotated into the world; origins at the optical centre.
__attribute__((target_clones("avx512f", "avx2", "default"))) void pinhole_rays(Lanes& l, const float* m,
                                                                               const float* c) {
  for (int k = 0; k < kPacket; ++k) {
    const float inv = 1.0f / std::sqrt(l.x[k] * l.x[k] + l.y[k] * l.y[k] + 1.0f);
    const float ux = l.x[k] * inv, uy = l.y[k] * inv, uz = inv;
    l.cos_axis[k] = uz;
    l.dx[k] = m[0] * ux + m[1] * uy + m[2] * uz;
    l.dy[k] = m[3] * ux + m[4] * uy + m[5] * uz;
    l.dz[k] = m[6] * ux + m[7] * uy + m[8] * uz;
    l.ox[k] = c[0];
    l.oy[k] = c[1];
    l.oz[k] = c[2];
    l.path_offset[k] = 0.0f;
  }
}

// World normals (normalised, facing the ray), hit points and depths for all lanes.
__attribute__((target_clones("avx512f", "avx2", "default"))) void shade_lanes(Lanes& l, const float* t,
                                                                              const float* axis, const float* c) {
  for (int k = 0; k < kPacket; ++k) {
    float gx = l.m[0][k] * l.gx[k] + l.m[1][k] * l.gy[k] + l.m[2][k] * l.gz[k];
    float gy = l.m[3][k] * l.gx[k] + l.m[4][k] * l.gy[k] + l.m[5][k] * l.gz[k];
    float gz = l.m[6][k] * l.gx[k] + l.m[7][k] * l.gy[k] + l.m[8][k] * l.gz[k];
    float sx = l.m[0][k] * l.sx[k] + l.m[1][k] * l.sy[k] + l.m[2][k] * l.sz[k];
    float sy = l.m[3][k] * l.sx[k] + l.m[4][k] * l.sy[k] + l.m[5][k] * l.sz[k];
    float sz = l.m[6][k] * l.sx[k] + l.m[7][k] * l.sy[k] + l.m[8][k] * l.sz[k];
    const float gl = std::sqrt(gx * gx + gy * gy + gz * gz), sl = std::sqrt(sx * sx + sy * sy + sz * sz);
    // Two-sided surfaces: turn both normals towards where the ray came from.
    const float facing = (gx * l.dx[k] + gy * l.dy[k] + gz * l.dz[k]) > 0 ? -1.0f : 1.0f;
    const float gi = gl > 0 ? facing / gl : 0.0f, si = sl > 0 ? facing / sl : 0.0f;
    l.gx[k] = gx * gi, l.gy[k] = gy * gi, l.gz[k] = gz * gi;
    l.sx[k] = sx * si, l.sy[k] = sy * si, l.sz[k] = sz * si;
    l.px[k] = l.ox[k] + t[k] * l.dx[k];
    l.py[k] = l.oy[k] + t[k] * l.dy[k];
    l.pz[k] = l.oz[k] + t[k] * l.dz[k];
    l.depth[k] = (l.px[k] - c[0]) * axis[0] + (l.py[k] - c[1]) * axis[1] + (l.pz[k] - c[2]) * axis[2];
  }
}

// shade_lanes for packets whose hits all share one instance: the normal matrix is one value
// for every lane, and without vertex normals the shading normal is the geometric one.
__attribute__((target_clones("avx512f", "avx2", "default"))) void shade_lanes_uniform(
    Lanes& l, const float* t, const float* axis, const float* c, const float* m, bool shading_normals) {
  for (int k = 0; k < kPacket; ++k) {
    const float gx = m[0] * l.gx[k] + m[1] * l.gy[k] + m[2] * l.gz[k];
    const float gy = m[3] * l.gx[k] + m[4] * l.gy[k] + m[5] * l.gz[k];
    const float gz = m[6] * l.gx[k] + m[7] * l.gy[k] + m[8] * l.gz[k];
    const float gl = std::sqrt(gx * gx + gy * gy + gz * gz);
    const float facing = (gx * l.dx[k] + gy * l.dy[k] + gz * l.dz[k]) > 0 ? -1.0f : 1.0f;
    const float gi = gl > 0 ? facing / gl : 0.0f;
    l.facing[k] = facing;
    l.gx[k] = gx * gi, l.gy[k] = gy * gi, l.gz[k] = gz * gi;
    l.px[k] = l.ox[k] + t[k] * l.dx[k];
    l.py[k] = l.oy[k] + t[k] * l.dy[k];
    l.pz[k] = l.oz[k] + t[k] * l.dz[k];
    l.depth[k] = (l.px[k] - c[0]) * axis[0] + (l.py[k] - c[1]) * axis[1] + (l.pz[k] - c[2]) * axis[2];
  }
  if (!shading_normals) {
    for (int k = 0; k < kPacket; ++k) l.sx[k] = l.gx[k], l.sy[k] = l.gy[k], l.sz[k] = l.gz[k];
    return;
  }
  for (int k = 0; k < kPacket; ++k) {
    const float sx = m[0] * l.sx[k] + m[1] * l.sy[k] + m[2] * l.sz[k];
    const float sy = m[3] * l.sx[k] + m[4] * l.sy[k] + m[5] * l.sz[k];
    const float sz = m[6] * l.sx[k] + m[7] * l.sy[k] + m[8] * l.sz[k];
    const float sl = std::sqrt(sx * sx + sy * sy + sz * sz);
    // Same side as the geometric normal, which already faces the ray.
    // Flipped with the geometric normal, as in shade_lanes.
    const float si = sl > 0 ? l.facing[k] / sl : 0.0f;
    l.sx[k] = sx * si, l.sy[k] = sy * si, l.sz[k] = sz * si;
  }
}

}  // namespace

void EmbreeRenderer::gather(const View& view, const Tile& tile, SampleBuffer& out) const {
  set_tracing_float_mode();
  const Lens& lens = *view.lens;
  const SamplePattern& pattern = *view.pattern;
  const int per_pixel = pattern.count();
  const int width = lens.intrinsics().width;
  const int light_count = int(view.lights.size());
  out.resize(tile.pixel_count() * per_pixel, light_count);

  const Eigen::Matrix3f rig_to_world = view.camera_to_world.orientation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f centre = view.camera_to_world.position.cast<float>();
  // OpenCV camera frame -> world: flip y and z into the rig frame, then rotate.
  Eigen::Matrix3f cv_to_world = rig_to_world;
  cv_to_world.col(1) *= -1.0f;
  cv_to_world.col(2) *= -1.0f;
  const Eigen::Vector3f axis_world = cv_to_world.col(2);
  const Eigen::Matrix<float, 3, 3, Eigen::RowMajor> cv_to_world_rows = cv_to_world;
  const bool thin = lens.thin_lens();
  const bool distorted = lens.distorted();
  const Intrinsics& intrinsics = lens.intrinsics();
  const double inv_fx = 1.0 / intrinsics.fx, inv_fy = 1.0 / intrinsics.fy;
  const float aperture_r = float(lens.aperture_radius_m()), focus = float(lens.focus_distance_m());
  if (!view.scene) throw std::logic_error("View without a posed scene");
  const auto& impl = static_cast<const EmbreePosedScene&>(*view.scene);
  if (light_count > 16) throw RuntimeError("at most 16 illuminators are supported");
  Eigen::Vector3f light_positions[16];
  bool light_at_centre[16];
  for (int l = 0; l < light_count; ++l) {
    light_positions[l] = view.lights[l].position_world.cast<float>();
    light_at_centre[l] = view.lights[l].at_optical_centre;
  }

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // neighbouring samples of one tile
  // Shadow rays fan out from the hit points: no coherence to promise. (Embree 3.13 hangs in
  // rtcOccluded16 with the coherent flag on packets like these.)
  RTCIntersectContext incoherent;
  rtcInitIntersectContext(&incoherent);
  alignas(64) RTCRayHit16 packet;
  alignas(64) RTCRay16 shadow;
  alignas(64) int valid[kPacket];
  alignas(64) int shadow_valid[kPacket];
  Lanes lanes;
  bool from_centre[kPacket];

  // Raw pointers, loaded once: stores through uint8_t may alias anything, so through the
  // vectors the compiler would reload every data pointer after each of them.
  float* const __restrict out_cos_axis = out.cos_axis.data();
  float* const __restrict out_depth_m = out.depth_m.data();
  float* const __restrict out_distance_m = out.distance_m.data();
  Vec3f* const __restrict out_geometric_normal = out.geometric_normal.data();
  uint8_t* const __restrict out_hit = out.hit.data();
  float* const __restrict out_light_cos = out.light_cos.data();
  float* const __restrict out_light_distance_m = out.light_distance_m.data();
  uint8_t* const __restrict out_light_visible = out.light_visible.data();
  uint32_t* const __restrict out_material_id = out.material_id.data();
  Vec3f* const __restrict out_normal = out.normal.data();
  int32_t* const __restrict out_object_id = out.object_id.data();
  int32_t* const __restrict out_pixel = out.pixel.data();
  Vec3f* const __restrict out_position = out.position.data();
  float* const __restrict out_reflectivity = out.reflectivity.data();
  uint16_t* const __restrict out_sample = out.sample.data();
  float* const __restrict out_weight = out.weight.data();

  const int total = out.count;
  int next_sample = 0, next_u = tile.x0, next_v = tile.y0;
  for (int first = 0; first < total; first += kPacket) {
    const int n = std::min(kPacket, total - first);
    bool any_special = false;  // a lane through a distorted lens or off the lens centre
    for (int k = 0; k < kPacket; ++k) {
      if (k >= n) {
        lanes.x[k] = lanes.y[k] = 0.0f;
        from_centre[k] = true;
        continue;
      }
      const int index = first + k;
      // Samples run pixel by pixel, row by row: step the counters instead of dividing.
      const int s = next_sample, u = next_u, v = next_v;
      if (++next_sample == per_pixel) {
        next_sample = 0;
        if (++next_u == tile.x1) {
          next_u = tile.x0;
          ++next_v;
        }
      }
      const PixelSample& ps = pattern[s];
      Eigen::Vector2d xy;
      if (!distorted) xy = {(u + ps.du - intrinsics.cx) * inv_fx, (v + ps.dv - intrinsics.cy) * inv_fy};
      else if (ps.du == 0 && ps.dv == 0) xy = lens.undistort_pixel(u, v);
      else xy = lens.undistort(u + ps.du, v + ps.dv);
      lanes.x[k] = float(xy.x());
      lanes.y[k] = float(xy.y());
      from_centre[k] = !(thin && (ps.lens.x() != 0 || ps.lens.y() != 0));
      any_special |= !from_centre[k];
      out_pixel[index] = v * width + u;
      out_sample[index] = uint16_t(s);
      out_weight[index] = float(ps.weight);
    }
    pinhole_rays(lanes, cv_to_world_rows.data(), centre.data());
    if (any_special) {
      for (int k = 0; k < n; ++k) {
        if (from_centre[k]) continue;
        // Through the lens point towards where the chief ray meets the plane of focus.
        const PixelSample& ps = pattern[out_sample[first + k]];
        const Eigen::Vector3f focus_point = Eigen::Vector3f(lanes.x[k], lanes.y[k], 1.0f) * focus;
        const Eigen::Vector3f origin_cv(float(ps.lens.x()) * aperture_r, float(ps.lens.y()) * aperture_r, 0.0f);
        const Eigen::Vector3f to_focus = focus_point - origin_cv;
        const Eigen::Vector3f o = centre + cv_to_world * origin_cv, d = cv_to_world * to_focus.normalized();
        lanes.ox[k] = o.x(), lanes.oy[k] = o.y(), lanes.oz[k] = o.z();
        lanes.dx[k] = d.x(), lanes.dy[k] = d.y(), lanes.dz[k] = d.z();
        lanes.path_offset[k] = focus_point.norm() - to_focus.norm();
      }
    }
    for (int k = 0; k < kPacket; ++k) {
      valid[k] = k < n ? -1 : 0;
      packet.ray.org_x[k] = lanes.ox[k];
      packet.ray.org_y[k] = lanes.oy[k];
      packet.ray.org_z[k] = lanes.oz[k];
      packet.ray.dir_x[k] = lanes.dx[k];
      packet.ray.dir_y[k] = lanes.dy[k];
      packet.ray.dir_z[k] = lanes.dz[k];
      packet.ray.tnear[k] = 0.0f;
      packet.ray.tfar[k] = std::numeric_limits<float>::infinity();
      packet.ray.mask[k] = 0xFFFFFFFF;
      packet.ray.time[k] = 0.0f;
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, impl.top, &context, &packet);

    // Per lane: the instance's normal matrix and the object-space normals (the per-triangle
    // tables of big meshes miss the cache, so ask for every lane's entries first).
    for (int k = 0; k < n; ++k) {
      if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      const Mesh& mesh = *impl.instances[packet.hit.instID[0][k]].mesh;
      const unsigned prim = packet.hit.primID[k];
      __builtin_prefetch(&mesh.triangle_material[prim]);
      __builtin_prefetch(&mesh.triangle_reflectivity[prim]);
      if (!mesh.normals.empty()) __builtin_prefetch(&mesh.triangles[prim]);
    }
    // Usually every hit of a packet lies on one instance: then its matrix is one value.
    unsigned shared = RTC_INVALID_GEOMETRY_ID;
    bool uniform = true;
    for (int k = 0; k < n; ++k) {
      if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
      if (shared == RTC_INVALID_GEOMETRY_ID) shared = packet.hit.instID[0][k];
      else uniform &= packet.hit.instID[0][k] == shared;
    }
    for (int k = 0; k < kPacket; ++k) {
      const bool hit = k < n && packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
      if (!hit) {
        if (!uniform)
          for (auto& row : lanes.m) row[k] = 0.0f;
        lanes.gx[k] = lanes.gy[k] = lanes.gz[k] = lanes.sx[k] = lanes.sy[k] = lanes.sz[k] = 0.0f;
        packet.ray.tfar[k] = 0.0f;
        continue;
      }
      const EmbreePosedScene::Instance& instance = impl.instances[packet.hit.instID[0][k]];
      const Mesh& mesh = *instance.mesh;
      if (!uniform)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) lanes.m[3 * r + c][k] = instance.normal_to_world(r, c);
      // Embree reports the normal in the instance's object space.
      lanes.gx[k] = packet.hit.Ng_x[k], lanes.gy[k] = packet.hit.Ng_y[k], lanes.gz[k] = packet.hit.Ng_z[k];
      if (mesh.normals.empty()) {
        lanes.sx[k] = lanes.gx[k], lanes.sy[k] = lanes.gy[k], lanes.sz[k] = lanes.gz[k];
      } else {
        const auto& tri = mesh.triangles[packet.hit.primID[k]];
        const Vec3f &n0 = mesh.normals[tri[0]], &n1 = mesh.normals[tri[1]], &n2 = mesh.normals[tri[2]];
        const float b1 = packet.hit.u[k], b2 = packet.hit.v[k], b0 = 1.0f - b1 - b2;
        lanes.sx[k] = b0 * n0.x + b1 * n1.x + b2 * n2.x;
        lanes.sy[k] = b0 * n0.y + b1 * n1.y + b2 * n2.y;
        lanes.sz[k] = b0 * n0.z + b1 * n1.z + b2 * n2.z;
      }
    }
    if (uniform && shared != RTC_INVALID_GEOMETRY_ID) {
      const EmbreePosedScene::Instance& instance = impl.instances[shared];
      const Eigen::Matrix<float, 3, 3, Eigen::RowMajor> m = instance.normal_to_world;
      shade_lanes_uniform(lanes, packet.ray.tfar, axis_world.data(), centre.data(), m.data(),
                          !instance.mesh->normals.empty());
    } else {
      shade_lanes(lanes, packet.ray.tfar, axis_world.data(), centre.data());
    }

    for (int k = 0; k < n; ++k) {
      const int index = first + k;
      out_cos_axis[index] = lanes.cos_axis[k];
      if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
        out_hit[index] = 0;
        out_object_id[index] = -1;
        out_distance_m[index] = out_depth_m[index] = out_reflectivity[index] = 0.0f;
        out_position[index] = out_normal[index] = out_geometric_normal[index] = Vec3f{};
        out_material_id[index] = 0;
        for (int l = 0; l < light_count; ++l) {
          out_light_distance_m[size_t(index) * light_count + l] = 0.0f;
          out_light_cos[size_t(index) * light_count + l] = 0.0f;
          out_light_visible[size_t(index) * light_count + l] = 0;
        }
        continue;
      }
      const EmbreePosedScene::Instance& instance = impl.instances[packet.hit.instID[0][k]];
      const Mesh& mesh = *instance.mesh;
      const unsigned prim = packet.hit.primID[k];
      const float t = packet.ray.tfar[k];
      out_hit[index] = 1;
      out_object_id[index] = instance.object_id;
      out_material_id[index] = mesh.triangle_material[prim];
      out_reflectivity[index] = instance.nir_reflectivity ? *instance.nir_reflectivity : mesh.triangle_reflectivity[prim];
      out_distance_m[index] = t + lanes.path_offset[k];
      out_depth_m[index] = from_centre[k] ? t * lanes.cos_axis[k] : lanes.depth[k];
      out_position[index] = {lanes.px[k], lanes.py[k], lanes.pz[k]};
      out_normal[index] = {lanes.sx[k], lanes.sy[k], lanes.sz[k]};
      out_geometric_normal[index] = {lanes.gx[k], lanes.gy[k], lanes.gz[k]};
      const Eigen::Vector3f p(lanes.px[k], lanes.py[k], lanes.pz[k]);
      const Eigen::Vector3f shading(lanes.sx[k], lanes.sy[k], lanes.sz[k]);
      const Eigen::Vector3f geometric(lanes.gx[k], lanes.gy[k], lanes.gz[k]);
      for (int l = 0; l < light_count; ++l) {
        const size_t slot = size_t(index) * light_count + l;
        if (from_centre[k] && light_at_centre[l]) {
          // The light sits where the ray started: same distance, seen along the ray, and
          // it sees exactly what the camera sees.
          out_light_distance_m[slot] = t;
          out_light_cos[slot] =
              std::max(0.0f, -(shading.x() * lanes.dx[k] + shading.y() * lanes.dy[k] + shading.z() * lanes.dz[k]));
          out_light_visible[slot] = 1;
          continue;
        }
        const Eigen::Vector3f to_light = light_positions[l] - p;
        const float d = to_light.norm();
        out_light_distance_m[slot] = d;
        out_light_cos[slot] = d > 0 ? std::max(0.0f, shading.dot(to_light) / d) : 0.0f;
        // A light on the far side of the surface (against the geometric normal) is blocked by it.
        out_light_visible[slot] = geometric.dot(to_light) > 0 ? 1 : 0;
      }
    }

    // Shadow packets: one per illuminator away from the optical centre.
    if (!view.shadows) continue;
    for (int l = 0; l < light_count; ++l) {
      if (light_at_centre[l]) continue;
      bool any = false;
      for (int k = 0; k < kPacket; ++k) {
        const int index = first + k;
        const size_t slot = size_t(index) * light_count + l;
        if (k >= n || !out_hit[index] || !out_light_visible[slot]) {
          shadow_valid[k] = 0;
          continue;
        }
        any = true;
        shadow_valid[k] = -1;
        const Vec3f& p = out_position[index];
        const Vec3f& g = out_geometric_normal[index];
        const float d = out_light_distance_m[slot];
        const Eigen::Vector3f dir = (light_positions[l] - Eigen::Vector3f(p.x, p.y, p.z)) / d;
        // Leave the surface by a small distance that scales with the scene, along the normal.
        const float offset = 1e-4f * std::max(1.0f, d);
        shadow.org_x[k] = p.x + g.x * offset;
        shadow.org_y[k] = p.y + g.y * offset;
        shadow.org_z[k] = p.z + g.z * offset;
        shadow.dir_x[k] = dir.x();
        shadow.dir_y[k] = dir.y();
        shadow.dir_z[k] = dir.z();
        shadow.tnear[k] = 0.0f;
        shadow.tfar[k] = d * (1.0f - 1e-4f);
        shadow.mask[k] = 0xFFFFFFFF;
        shadow.time[k] = 0.0f;
        shadow.flags[k] = 0;
      }
      if (!any) continue;
      rtcOccluded16(shadow_valid, impl.top, &incoherent, &shadow);
      for (int k = 0; k < n; ++k)
        if (shadow_valid[k] && shadow.tfar[k] == -std::numeric_limits<float>::infinity())
          out_light_visible[size_t(first + k) * light_count + l] = 0;
    }
  }
}

}  // namespace tof
