#include "mesh_bvh.h"

#include <atomic>
#include <cstring>
#include <map>
#include <mutex>
#include <string>

#include "tof/core/error.h"
#include "tof/render/embree_device.h"

namespace tof {

void throw_if_embree_failed(RTCDevice device, const char* what) {
  if (RTCError e = rtcGetDeviceError(device); e != RTC_ERROR_NONE)
    throw RuntimeError(e == RTC_ERROR_OUT_OF_MEMORY
                           ? std::string("Embree ran out of memory building ") + what
                           : std::string("Embree could not build ") + what + " (error " + std::to_string(int(e)) + ")");
}

namespace {
std::atomic<size_t> builds{0};
}  // namespace

size_t mesh_bvh_builds() { return builds.load(); }

MeshBvh::MeshBvh(const Mesh& mesh) {
  ++builds;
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
  scene_ = rtcNewScene(device);
  rtcAttachGeometryByID(scene_, geometry, 0);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene_);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
    rtcReleaseScene(scene_);
    scene_ = nullptr;
    throw_if_embree_failed(device, "a mesh");
  }
}

MeshBvh::~MeshBvh() {
  if (scene_) rtcReleaseScene(scene_);
}

namespace {

// A BVH with the owner of its mesh: while the entry's BVH lives, so does the mesh, so no
// other mesh can have its address.
struct OwnedBvh {
  MeshBvh bvh;
  std::shared_ptr<const void> owner;
  OwnedBvh(const Mesh& mesh, std::shared_ptr<const void> owner_) : bvh(mesh), owner(std::move(owner_)) {}
};

}  // namespace

std::shared_ptr<const MeshBvh> shared_mesh_bvh(const Mesh& mesh, std::shared_ptr<const void> owner) {
  static std::mutex mutex;
  static std::map<const Mesh*, std::weak_ptr<const MeshBvh>> built;
  {
    std::lock_guard lock(mutex);
    for (auto it = built.begin(); it != built.end();)  // entries whose BVH is gone
      it = it->second.expired() ? built.erase(it) : std::next(it);
    if (auto it = built.find(&mesh); it != built.end())
      if (auto bvh = it->second.lock()) return bvh;
  }
  // Built outside the lock: a large mesh takes a while, and other meshes need not wait.
  auto owned = std::make_shared<const OwnedBvh>(mesh, std::move(owner));
  std::shared_ptr<const MeshBvh> bvh(owned, &owned->bvh);
  std::lock_guard lock(mutex);
  if (auto it = built.find(&mesh); it != built.end())
    if (auto other = it->second.lock()) return other;  // another thread built it meanwhile
  built[&mesh] = bvh;
  return bvh;
}

}  // namespace tof
