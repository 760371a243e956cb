#include "tof/render/embree_renderer.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "tof/core/error.h"
#include "tof/render/embree_device.h"

namespace tof {

struct EmbreeRenderer::Impl {
  struct Instance {
    const Mesh* mesh;
    Eigen::Matrix3f normal_to_world;  // inverse transpose of the linear part
    std::optional<float> nir_reflectivity;
  };
  std::map<const Mesh*, RTCScene> mesh_scenes;
  std::vector<Instance> instances;
  RTCScene top = nullptr;

  ~Impl() {
    if (top) rtcReleaseScene(top);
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
};

EmbreeRenderer::EmbreeRenderer(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  RTCDevice device = embree_device();
  impl_->top = rtcNewScene(device);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& object = scene.objects[i];
    const Mesh* mesh = object.mesh.get();
    RTCScene& mesh_scene = impl_->mesh_scenes[mesh];
    if (!mesh_scene) mesh_scene = impl_->build_mesh_scene(*mesh);

    const Eigen::Affine3d object_to_world = object.pose.matrix();
    impl_->instances.push_back(
        {mesh, object_to_world.linear().inverse().transpose().cast<float>(), object.nir_reflectivity});

    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(geometry, mesh_scene);
    Eigen::Matrix<float, 3, 4> xfm = object_to_world.matrix().topRows<3>().cast<float>();
    rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm.data());
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(impl_->top, geometry, static_cast<unsigned>(i));
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(impl_->top);
  Impl::throw_if_failed(device, "the scene");
}

EmbreeRenderer::~EmbreeRenderer() = default;

void* EmbreeRenderer::embree_scene() const { return impl_->top; }

namespace {

constexpr int kPacket = 16;

// Where one sample's ray starts and goes, in the world and in the OpenCV camera frame.
struct SampleRay {
  Eigen::Vector3f origin_world, dir_world;
  float cos_axis;         // chief ray against the optical axis
  float path_offset_m;    // thin lens: added to the hit distance (equal optical paths)
};

}  // namespace

void EmbreeRenderer::gather(const View& view, const Tile& tile, SampleBuffer& out) const {
  set_tracing_float_mode();
  const Lens& lens = *view.lens;
  const SamplePattern& pattern = *view.pattern;
  const int per_pixel = pattern.count();
  const int tile_w = tile.x1 - tile.x0;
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
  const bool thin = lens.thin_lens();
  const float aperture_r = float(lens.aperture_radius_m()), focus = float(lens.focus_distance_m());
  const Impl& impl = *impl_;

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRayHit16 packet;
  alignas(64) RTCRay16 shadow;
  alignas(64) int valid[kPacket];
  alignas(64) int shadow_valid[kPacket];
  SampleRay rays[kPacket];

  for (int first = 0; first < out.count; first += kPacket) {
    const int n = std::min(kPacket, out.count - first);
    for (int k = 0; k < kPacket; ++k) {
      if (k >= n) {
        valid[k] = 0;
        continue;
      }
      const int index = first + k;
      const int pixel_in_tile = index / per_pixel, s = index % per_pixel;
      const int u = tile.x0 + pixel_in_tile % tile_w, v = tile.y0 + pixel_in_tile / tile_w;
      const PixelSample& ps = pattern[s];
      const Eigen::Vector2d xy =
          (ps.du == 0 && ps.dv == 0) ? lens.undistort_pixel(u, v) : lens.undistort(u + ps.du, v + ps.dv);
      Eigen::Vector3f chief(float(xy.x()), float(xy.y()), 1.0f);
      const float chief_len = chief.norm();
      SampleRay& ray = rays[k];
      ray.cos_axis = 1.0f / chief_len;
      Eigen::Vector3f origin_cv = Eigen::Vector3f::Zero(), dir_cv = chief / chief_len;
      ray.path_offset_m = 0.0f;
      if (thin && (ps.lens.x() != 0 || ps.lens.y() != 0)) {
        // Through the lens point towards where the chief ray meets the plane of focus.
        const Eigen::Vector3f focus_point = chief * focus;
        origin_cv = Eigen::Vector3f(float(ps.lens.x()) * aperture_r, float(ps.lens.y()) * aperture_r, 0.0f);
        const Eigen::Vector3f to_focus = focus_point - origin_cv;
        dir_cv = to_focus.normalized();
        ray.path_offset_m = focus_point.norm() - to_focus.norm();
      }
      ray.origin_world = centre + cv_to_world * origin_cv;
      ray.dir_world = cv_to_world * dir_cv;
      valid[k] = -1;
      packet.ray.org_x[k] = ray.origin_world.x();
      packet.ray.org_y[k] = ray.origin_world.y();
      packet.ray.org_z[k] = ray.origin_world.z();
      packet.ray.dir_x[k] = ray.dir_world.x();
      packet.ray.dir_y[k] = ray.dir_world.y();
      packet.ray.dir_z[k] = ray.dir_world.z();
      packet.ray.tnear[k] = 0.0f;
      packet.ray.tfar[k] = std::numeric_limits<float>::infinity();
      packet.ray.mask[k] = 0xFFFFFFFF;
      packet.ray.time[k] = 0.0f;
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      out.pixel[index] = v * width + u;
      out.sample[index] = uint16_t(s);
      out.weight[index] = float(ps.weight);
    }
    rtcIntersect16(valid, impl.top, &context, &packet);

    for (int k = 0; k < n; ++k) {
      const int index = first + k;
      const SampleRay& ray = rays[k];
      out.cos_axis[index] = ray.cos_axis;
      if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
        out.hit[index] = 0;
        out.object_id[index] = -1;
        out.distance_m[index] = out.depth_m[index] = out.reflectivity[index] = 0.0f;
        out.position[index] = out.normal[index] = out.geometric_normal[index] = Vec3f{};
        out.material_id[index] = 0;
        for (int l = 0; l < light_count; ++l) {
          out.light_distance_m[size_t(index) * light_count + l] = 0.0f;
          out.light_cos[size_t(index) * light_count + l] = 0.0f;
          out.light_visible[size_t(index) * light_count + l] = 0;
        }
        continue;
      }
      const unsigned object = packet.hit.instID[0][k];
      const Impl::Instance& instance = impl.instances[object];
      const Mesh& mesh = *instance.mesh;
      const unsigned prim = packet.hit.primID[k];
      const float t = packet.ray.tfar[k];
      // Embree reports the normal in the instance's object space.
      Eigen::Vector3f geometric(packet.hit.Ng_x[k], packet.hit.Ng_y[k], packet.hit.Ng_z[k]);
      Eigen::Vector3f shading = geometric;
      if (!mesh.normals.empty()) {
        const auto& tri = mesh.triangles[prim];
        const Vec3f &n0 = mesh.normals[tri[0]], &n1 = mesh.normals[tri[1]], &n2 = mesh.normals[tri[2]];
        const float b1 = packet.hit.u[k], b2 = packet.hit.v[k], b0 = 1.0f - b1 - b2;
        shading = {b0 * n0.x + b1 * n1.x + b2 * n2.x, b0 * n0.y + b1 * n1.y + b2 * n2.y,
                   b0 * n0.z + b1 * n1.z + b2 * n2.z};
      }
      geometric = (instance.normal_to_world * geometric).normalized();
      shading = (instance.normal_to_world * shading).normalized();
      // Every surface is two-sided: normals face where the ray came from.
      if (geometric.dot(ray.dir_world) > 0) {
        geometric = -geometric;
        shading = -shading;
      }
      const Eigen::Vector3f p = ray.origin_world + t * ray.dir_world;
      out.hit[index] = 1;
      out.object_id[index] = int32_t(object);
      out.material_id[index] = mesh.triangle_material[prim];
      out.reflectivity[index] = instance.nir_reflectivity ? *instance.nir_reflectivity : mesh.triangle_reflectivity[prim];
      out.distance_m[index] = t + ray.path_offset_m;
      out.depth_m[index] = (p - centre).dot(axis_world);
      out.position[index] = {p.x(), p.y(), p.z()};
      out.normal[index] = {shading.x(), shading.y(), shading.z()};
      out.geometric_normal[index] = {geometric.x(), geometric.y(), geometric.z()};
      for (int l = 0; l < light_count; ++l) {
        const Eigen::Vector3f to_light = view.lights[l].position_world.cast<float>() - p;
        const float d = to_light.norm();
        const size_t slot = size_t(index) * light_count + l;
        out.light_distance_m[slot] = d;
        out.light_cos[slot] = d > 0 ? std::max(0.0f, shading.dot(to_light) / d) : 0.0f;
        // A light at the optical centre sees exactly what the camera sees; one on the far
        // side of the surface (cosine 0 against the geometric normal) is blocked by it.
        out.light_visible[slot] = geometric.dot(to_light) > 0 ? 1 : 0;
      }
    }

    // Shadow packets: one per illuminator away from the optical centre.
    if (!view.shadows) continue;
    for (int l = 0; l < light_count; ++l) {
      if (view.lights[l].at_optical_centre) continue;
      bool any = false;
      for (int k = 0; k < kPacket; ++k) {
        const int index = first + k;
        const size_t slot = size_t(index) * light_count + l;
        if (k >= n || !out.hit[index] || !out.light_visible[slot]) {
          shadow_valid[k] = 0;
          continue;
        }
        any = true;
        shadow_valid[k] = -1;
        const Vec3f& p = out.position[index];
        const Vec3f& g = out.geometric_normal[index];
        const float d = out.light_distance_m[slot];
        const Eigen::Vector3f dir = (view.lights[l].position_world.cast<float>() - Eigen::Vector3f(p.x, p.y, p.z)) / d;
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
      rtcOccluded16(shadow_valid, impl.top, &context, &shadow);
      for (int k = 0; k < n; ++k)
        if (shadow_valid[k] && shadow.tfar[k] == -std::numeric_limits<float>::infinity())
          out.light_visible[size_t(first + k) * light_count + l] = 0;
    }
  }
}

}  // namespace tof
