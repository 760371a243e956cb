#include "tof/render/embree_renderer.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tof/core/error.h"
#include "tof/render/embree_device.h"

namespace tof {

struct EmbreeRenderer::Impl {
  struct Instance {
    const Mesh* mesh;
    Eigen::Affine3d object_to_world;
    Eigen::Matrix3d normal_to_world;  // inverse transpose of the linear part
    std::optional<float> nir_reflectivity;
  };
  std::map<const Mesh*, RTCScene> mesh_scenes;
  std::vector<Instance> instances;
  RTCScene top = nullptr;

  ~Impl() {
    if (top) rtcReleaseScene(top);
    for (auto& [mesh, s] : mesh_scenes) rtcReleaseScene(s);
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
    if (RTCError e = rtcGetDeviceError(device); e != RTC_ERROR_NONE) {
      rtcReleaseScene(scene);
      throw RuntimeError(e == RTC_ERROR_OUT_OF_MEMORY ? "Embree ran out of memory building a mesh"
                                                      : "Embree could not build a mesh (error " + std::to_string(int(e)) + ")");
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

    Impl::Instance instance{mesh, object.pose.matrix(), {}, object.nir_reflectivity};
    instance.normal_to_world = instance.object_to_world.linear().inverse().transpose();
    impl_->instances.push_back(instance);

    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(geometry, mesh_scene);
    Eigen::Matrix<float, 3, 4> xfm = instance.object_to_world.matrix().topRows<3>().cast<float>();
    rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm.data());
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(impl_->top, geometry, static_cast<unsigned>(i));
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(impl_->top);
  if (RTCError e = rtcGetDeviceError(device); e != RTC_ERROR_NONE)
    throw RuntimeError(e == RTC_ERROR_OUT_OF_MEMORY ? "Embree ran out of memory building the scene"
                                                    : "Embree could not build the scene (error " + std::to_string(int(e)) + ")");
}

EmbreeRenderer::~EmbreeRenderer() = default;

Frame EmbreeRenderer::render_ground_truth(const Intrinsics& k, const Pose& camera_to_world) const {
  Frame frame;
  const int w = k.width, h = k.height;
  float* distance = frame.add("gt_distance", DType::f32, w, h).data<float>();
  float* depth = frame.add("gt_depth", DType::f32, w, h).data<float>();
  float* normal = frame.add("gt_normal", DType::f32, w, h, 3).data<float>();
  int32_t* object_id = frame.add("object_id", DType::i32, w, h).data<int32_t>();
  float* reflectivity = frame.add("reflectivity", DType::f32, w, h).data<float>();

  const Eigen::Matrix3d rig_to_world = camera_to_world.orientation.toRotationMatrix();
  const Eigen::Vector3d origin = camera_to_world.position;
  const Impl& impl = *impl_;

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    set_tracing_float_mode();
    RTCIntersectContext context;
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < w; ++u) {
        const size_t p = size_t(v) * w + u;
        const Eigen::Vector3d ray_cv = k.pinhole_ray(u, v);
        const Eigen::Vector3d dir = rig_to_world * opencv_to_rig(ray_cv);
        rtcInitIntersectContext(&context);
        RTCRayHit rh{};
        rh.ray.org_x = float(origin.x());
        rh.ray.org_y = float(origin.y());
        rh.ray.org_z = float(origin.z());
        rh.ray.dir_x = float(dir.x());
        rh.ray.dir_y = float(dir.y());
        rh.ray.dir_z = float(dir.z());
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = std::numeric_limits<float>::infinity();
        rh.ray.mask = 0xFFFFFFFF;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(impl.top, &context, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
          distance[p] = depth[p] = reflectivity[p] = 0.0f;
          normal[3 * p] = normal[3 * p + 1] = normal[3 * p + 2] = 0.0f;
          object_id[p] = -1;
          continue;
        }
        const Impl::Instance& instance = impl.instances[rh.hit.instID[0]];
        const Mesh& mesh = *instance.mesh;
        const unsigned prim = rh.hit.primID;
        // Embree reports the hit normal in the instance's object space.
        Eigen::Vector3d geometric(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
        Eigen::Vector3d shading = geometric;
        if (!mesh.normals.empty()) {
          const auto& t = mesh.triangles[prim];
          const Vec3f &n0 = mesh.normals[t[0]], &n1 = mesh.normals[t[1]], &n2 = mesh.normals[t[2]];
          const double b1 = rh.hit.u, b2 = rh.hit.v, b0 = 1.0 - b1 - b2;
          shading = Eigen::Vector3d(b0 * n0.x + b1 * n1.x + b2 * n2.x, b0 * n0.y + b1 * n1.y + b2 * n2.y,
                                    b0 * n0.z + b1 * n1.z + b2 * n2.z);
        }
        geometric = instance.normal_to_world * geometric;
        shading = (instance.normal_to_world * shading).normalized();
        // Every surface is two-sided: the normal faces the camera.
        if (geometric.dot(dir) > 0) shading = -shading;
        const Eigen::Vector3d n_cv = rig_to_opencv(rig_to_world.transpose() * shading);

        distance[p] = rh.ray.tfar;  // the ray direction is a unit vector
        depth[p] = float(rh.ray.tfar * ray_cv.z());
        normal[3 * p] = float(n_cv.x());
        normal[3 * p + 1] = float(n_cv.y());
        normal[3 * p + 2] = float(n_cv.z());
        object_id[p] = static_cast<int32_t>(rh.hit.instID[0]);
        reflectivity[p] = instance.nir_reflectivity ? *instance.nir_reflectivity : mesh.triangle_reflectivity[prim];
      }
    }
  });
  return frame;
}

}  // namespace tof
