#include "tof/core/target_clones.h"
#include "tof/render/embree_renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "embree_scene.h"
#include "mesh_bvh.h"
#include "mirror_planes.h"
#include "path_tracer.h"
#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/render/camera_rays.h"
#include "tof/render/embree_device.h"

namespace tof {

struct EmbreeRenderer::Impl {
  explicit Impl(const Scene& scene) : surfaces(scene) {}

  // One Embree instance: an object's static mesh, or one animated part of its model.
  struct Object {
    const Mesh* mesh;
    RTCScene mesh_scene;
    int32_t object_id;
    const PoseTrack* track;
    const ModelAnimation* animation;  // with `part`: the part's frame inside the model
    int part = -1;
    std::optional<float> reflectivity;  // see PosedInstance
    std::optional<uint32_t> material_id;
    Surface surface;
    std::vector<Surface> by_material;
    // A mirror's planes in object space (point, unit normal), for image sources.
    std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>> mirror_planes;
  };
  SceneSurfaces surfaces;  // the objects' reflection models, shared by their instances
  mutable std::atomic<uint64_t> camera_rays{0}, indirect_rays{0}, shadow_rays{0};
  std::vector<std::shared_ptr<const Model>> models;  // keeps meshes, tracks and animations alive
  std::vector<PoseTrack> tracks;
  std::map<const Mesh*, std::shared_ptr<const MeshBvh>> mesh_bvhs;  // shared with other renderers of the same meshes

  template <class T>
  static std::optional<T> constant(const std::vector<T>& values) {
    if (values.empty() || std::any_of(values.begin(), values.end(), [&](const T& v) { return v != values[0]; }))
      return std::nullopt;
    return values[0];
  }
  std::vector<Object> objects;
  std::shared_ptr<const EmbreePosedScene> static_scene;  // when nothing moves

  ~Impl() { static_scene.reset(); }  // its instances before the BVHs they instance

  std::shared_ptr<const EmbreePosedScene> build_posed(double time_s) const {
    RTCDevice device = embree_device();
    auto posed = std::make_shared<EmbreePosedScene>();
    posed->time_s = time_s;
    posed->top = rtcNewScene(device);
    // Each animated model's part frames, evaluated once per model for this time.
    std::map<const ModelAnimation*, std::vector<Eigen::Affine3d>> frames;
    for (const Object& object : objects)
      if (object.animation && !frames.count(object.animation))
        frames[object.animation] = object.animation->part_frames(time_s);
    for (size_t i = 0; i < objects.size(); ++i) {
      const Object& object = objects[i];
      Eigen::Affine3d object_to_world = object.track->at(time_s).matrix();
      if (object.animation) object_to_world = object_to_world * frames[object.animation][size_t(object.part)];
      // The last check before Embree (which asserts on them): a model's animation may give a
      // non-finite or far pose that no key of the scene's own could.
      if (!object_to_world.matrix().allFinite() || object_to_world.translation().cwiseAbs().maxCoeff() > 1e6)
        throw InputError(
            fmt::format("object {}: its pose at t = {:g} s is not finite or beyond 1e6 m (its model "
                        "file's animation)",
                        object.object_id, time_s));
      const Eigen::Matrix3f normal_to_world = object_to_world.linear().inverse().transpose().cast<float>();
      posed->instance_to_world.push_back(object_to_world);
      posed->instances.push_back({object.mesh, object.object_id, normal_to_world, object.reflectivity,
                                  object.material_id, object.surface, object.by_material});
      posed->all_lambertian &= object.surface.lambertian;
      for (const auto& surface : object.by_material) posed->all_lambertian &= surface.lambertian;
      const Eigen::Affine3f to_world = object_to_world.cast<float>();
      for (const auto& [point, normal] : object.mirror_planes)
        posed->mirror_planes.push_back({to_world * point, (normal_to_world * normal).normalized(), unsigned(i)});
      RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(geometry, object.mesh_scene);
      Eigen::Matrix<float, 3, 4> xfm = object_to_world.matrix().topRows<3>().cast<float>();
      rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm.data());
      rtcCommitGeometry(geometry);
      rtcAttachGeometryByID(posed->top, geometry, static_cast<unsigned>(i));
      rtcReleaseGeometry(geometry);
    }
    rtcCommitScene(posed->top);
    throw_if_embree_failed(device, "the scene");
    return posed;
  }
};

EmbreeRenderer::EmbreeRenderer(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {
  bool animated = false;
  impl_->tracks.reserve(scene.objects.size());  // Objects point into it
  for (size_t id = 0; id < scene.objects.size(); ++id) {
    const SceneObject& object = scene.objects[id];
    impl_->models.push_back(object.model);
    impl_->tracks.push_back(object.track);
    const PoseTrack* track = &impl_->tracks.back();
    const Surface& surface = impl_->surfaces.object(id);
    auto add = [&](const Mesh& mesh, int part) {
      if (mesh.empty()) return;
      std::shared_ptr<const MeshBvh>& bvh = impl_->mesh_bvhs[&mesh];
      if (!bvh) bvh = shared_mesh_bvh(mesh, object.model);
      RTCScene mesh_scene = bvh->scene();
      impl_->objects.push_back(
          {&mesh, mesh_scene, int32_t(id), track, part >= 0 ? object.model->animation.get() : nullptr, part,
           object.nir_reflectivity ? object.nir_reflectivity
           : mesh.textures.empty() ? Impl::constant(mesh.triangle_reflectivity)
                                   : std::nullopt,  // looked up per hit
           Impl::constant(mesh.triangle_material), surface, impl_->surfaces.by_material(id, mesh),
           surface.material->purely_specular() ? mirror_planes_of(mesh)
                                               : std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>>{}});
    };
    add(object.model->static_mesh, -1);
    for (size_t p = 0; p < object.model->parts.size(); ++p) add(object.model->parts[p], int(p));
    animated |= object.track.animated() || !object.model->parts.empty();
  }
  if (!animated) impl_->static_scene = impl_->build_posed(0.0);
}

EmbreeRenderer::~EmbreeRenderer() = default;

std::shared_ptr<const PosedScene> EmbreeRenderer::pose(double time_s) const {
  if (impl_->static_scene) return impl_->static_scene;
  return impl_->build_posed(time_s);
}

bool EmbreeRenderer::static_scene() const { return impl_->static_scene != nullptr; }

void* EmbreeRenderer::embree_scene(const PosedScene& posed) { return static_cast<const EmbreePosedScene&>(posed).top; }

EmbreeRenderer::RayCounts EmbreeRenderer::ray_counts() const {
  return {impl_->camera_rays.load(), impl_->indirect_rays.load(), impl_->shadow_rays.load()};
}

namespace {

constexpr int kPacket = 16;
static_assert(SampleBuffer::kPadding == kPacket, "the store loops write whole packets");

#define TOF_LANE_LOOP TOF_TARGET_CLONES

// One packet's values per lane, structure of arrays, so that the arithmetic below runs as
// plain loops over 16 lanes that the compiler turns into SIMD (target_clones picks AVX-512 or
// AVX2 at run time). Only +, -, *, /, sqrt and selects are used there, and floating-point
// contraction is off (-ffp-contract=off), so every ISA gives the same bits. Lanes past the
// packet's sample count are misses.
struct alignas(64) Lanes {
  float x[kPacket], y[kPacket];  // chief ray through the sample, OpenCV frame, z = 1
  float cos_axis[kPacket];
  float ox[kPacket], oy[kPacket], oz[kPacket], dx[kPacket], dy[kPacket], dz[kPacket];
  float path_offset[kPacket];
  int32_t from_centre[kPacket];  // 1 when the ray starts at the optical centre
  int32_t hit[kPacket];
  float t[kPacket];                             // ray parameter of the hit, 0 for a miss
  float m[9][kPacket];                          // the hit instance's normal matrix, row-major
  float gx[kPacket], gy[kPacket], gz[kPacket];  // geometric normal, object space -> world
  float sx[kPacket], sy[kPacket], sz[kPacket];  // shading normal, object space -> world
  float px[kPacket], py[kPacket], pz[kPacket];
  float depth[kPacket];
  int32_t object_id[kPacket];
  uint32_t material_id[kPacket];
  float reflectivity[kPacket];
  float light_distance[kPacket], light_cos[kPacket];  // of the illuminator in hand
  int32_t light_visible[kPacket];
};

// (Parameters are __restrict: without it the compiler must assume that a store into `l` may
// change the other arguments, and leaves the loops scalar.)

// Unit chief rays through the samples' points (x, y, 1) on the image plane, rotated into the
// world, from the optical centre: into the lanes and Embree's packet, with `n` valid lanes.
TOF_LANE_LOOP void pinhole_rays(Lanes& __restrict l, RTCRayHit16& __restrict packet, int* __restrict valid, int n,
                                const float* __restrict x, const float* __restrict y, const float* __restrict m,
                                const float* __restrict c) {
  for (int k = 0; k < kPacket; ++k) {
    const float inv = 1.0f / std::sqrt(x[k] * x[k] + y[k] * y[k] + 1.0f);
    const float ux = x[k] * inv, uy = y[k] * inv, uz = inv;
    l.x[k] = x[k], l.y[k] = y[k];
    l.cos_axis[k] = uz;
    l.dx[k] = m[0] * ux + m[1] * uy + m[2] * uz;
    l.dy[k] = m[3] * ux + m[4] * uy + m[5] * uz;
    l.dz[k] = m[6] * ux + m[7] * uy + m[8] * uz;
    l.ox[k] = c[0], l.oy[k] = c[1], l.oz[k] = c[2];
    l.path_offset[k] = 0.0f;
    valid[k] = k < n ? -1 : 0;
    packet.ray.org_x[k] = c[0], packet.ray.org_y[k] = c[1], packet.ray.org_z[k] = c[2];
    packet.ray.dir_x[k] = l.dx[k], packet.ray.dir_y[k] = l.dy[k], packet.ray.dir_z[k] = l.dz[k];
    packet.ray.tnear[k] = 0.0f;
    packet.ray.tfar[k] = std::numeric_limits<float>::infinity();
    packet.ray.mask[k] = 0xFFFFFFFF;
    packet.ray.time[k] = 0.0f;
    packet.ray.flags[k] = 0;
    packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
}

// Whether every hit of the packet lies on instance `id`.
TOF_LANE_LOOP bool all_hits_on(const RTCRayHit16& __restrict packet, int n, unsigned id) {
  int other = 0;
  for (int k = 0; k < kPacket; ++k)
    other |= (k < n) & (packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) & (packet.hit.instID[0][k] != id);
  return other == 0;
}

// Normalises both world normals and turns them towards where the ray came from (every
// surface is two-sided); hit points and z depths. Misses come out as zeros.
TOF_LANE_LOOP void finish_lanes(Lanes& __restrict l, const float* __restrict axis, const float* __restrict c) {
  for (int k = 0; k < kPacket; ++k) {
    const float gx = l.gx[k], gy = l.gy[k], gz = l.gz[k], sx = l.sx[k], sy = l.sy[k], sz = l.sz[k];
    const float gl = std::sqrt(gx * gx + gy * gy + gz * gz), sl = std::sqrt(sx * sx + sy * sy + sz * sz);
    const float facing = (gx * l.dx[k] + gy * l.dy[k] + gz * l.dz[k]) > 0 ? -1.0f : 1.0f;
    const float gi = gl > 0 ? facing / gl : 0.0f, si = sl > 0 ? facing / sl : 0.0f;
    l.gx[k] = gx * gi, l.gy[k] = gy * gi, l.gz[k] = gz * gi;
    l.sx[k] = sx * si, l.sy[k] = sy * si, l.sz[k] = sz * si;
    // t is 0 for a miss: its point is the ray origin, masked below.
    const float t = l.t[k];
    const float px = l.ox[k] + t * l.dx[k], py = l.oy[k] + t * l.dy[k], pz = l.oz[k] + t * l.dz[k];
    const bool hit = l.hit[k] != 0;
    l.px[k] = hit ? px : 0.0f;
    l.py[k] = hit ? py : 0.0f;
    l.pz[k] = hit ? pz : 0.0f;
    // Along the chief ray, depth is t cos_axis; a thin-lens ray measures its hit point.
    const float measured = (px - c[0]) * axis[0] + (py - c[1]) * axis[1] + (pz - c[2]) * axis[2];
    const float along = t * l.cos_axis[k];
    l.depth[k] = hit ? (l.from_centre[k] != 0 ? along : measured) : 0.0f;
  }
}

// Object-space normals of every lane through the instance's normal matrix (per lane).
TOF_LANE_LOOP void normals_to_world(Lanes& __restrict l) {
  for (int k = 0; k < kPacket; ++k) {
    const float gx = l.gx[k], gy = l.gy[k], gz = l.gz[k], sx = l.sx[k], sy = l.sy[k], sz = l.sz[k];
    l.gx[k] = l.m[0][k] * gx + l.m[1][k] * gy + l.m[2][k] * gz;
    l.gy[k] = l.m[3][k] * gx + l.m[4][k] * gy + l.m[5][k] * gz;
    l.gz[k] = l.m[6][k] * gx + l.m[7][k] * gy + l.m[8][k] * gz;
    l.sx[k] = l.m[0][k] * sx + l.m[1][k] * sy + l.m[2][k] * sz;
    l.sy[k] = l.m[3][k] * sx + l.m[4][k] * sy + l.m[5][k] * sz;
    l.sz[k] = l.m[6][k] * sx + l.m[7][k] * sy + l.m[8][k] * sz;
  }
}

// Distance, cosine and (before shadow rays) whether one illuminator lights each lane: the
// point is in front of the surface and inside the light's cone (about its own position and
// `axis`, cosine of the half angle `cone_cos`; -2 for an isotropic light).
TOF_LANE_LOOP void light_lanes(Lanes& __restrict l, const float* __restrict light, int at_centre,
                               const float* __restrict axis, float cone_cos) {
  for (int k = 0; k < kPacket; ++k) {
    const float tx = light[0] - l.px[k], ty = light[1] - l.py[k], tz = light[2] - l.pz[k];
    const float d = std::sqrt(tx * tx + ty * ty + tz * tz);
    const float towards = l.sx[k] * tx + l.sy[k] * ty + l.sz[k] * tz;
    const float cos_off = d > 0 ? std::max(0.0f, towards / d) : 0.0f;
    // A light on the far side of the surface (against the geometric normal) is blocked by it.
    const int32_t visible_off = (l.gx[k] * tx + l.gy[k] * ty + l.gz[k] * tz) > 0 ? 1 : 0;
    // The emission angle: from the light's axis to the direction towards the point.
    const float emission_off = d > 0 ? -(axis[0] * tx + axis[1] * ty + axis[2] * tz) / d : 1.0f;
    // The light sits where the ray started: same distance, seen along the ray, and it sees
    // exactly what the camera sees, at the ray's angle to the optical axis.
    const float cos_ray = std::max(0.0f, -(l.sx[k] * l.dx[k] + l.sy[k] * l.dy[k] + l.sz[k] * l.dz[k]));
    const bool same = (at_centre != 0) & (l.from_centre[k] != 0);
    const bool hit = l.hit[k] != 0;
    const bool in_cone = (same ? l.cos_axis[k] : emission_off) >= cone_cos;
    l.light_distance[k] = hit ? (same ? l.t[k] : d) : 0.0f;
    l.light_cos[k] = hit ? (same ? cos_ray : cos_off) : 0.0f;
    l.light_visible[k] = (hit & in_cone) ? (same ? 1 : visible_off) : 0;
  }
}

// The per-lane hit values when every hit lies on one instance whose triangles share one
// reflectivity and material and which has no vertex normals (the common case): a loop, no
// table lookups. `m` is the instance's normal matrix, row-major.
TOF_LANE_LOOP void uniform_hits(Lanes& __restrict l, const RTCRayHit16& __restrict packet, int n, int32_t object_id,
                                float reflectivity, uint32_t material_id, const float* __restrict m) {
  for (int k = 0; k < kPacket; ++k) {
    const bool hit = (k < n) & (packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID);
    // Embree reports the normal in the instance's object space.
    const float t = packet.ray.tfar[k], nx = packet.hit.Ng_x[k], ny = packet.hit.Ng_y[k], nz = packet.hit.Ng_z[k];
    l.hit[k] = hit ? 1 : 0;
    l.t[k] = hit ? t : 0.0f;
    l.object_id[k] = hit ? object_id : -1;
    l.material_id[k] = hit ? material_id : 0u;
    l.reflectivity[k] = hit ? reflectivity : 0.0f;
    const float gx = hit ? nx : 0.0f, gy = hit ? ny : 0.0f, gz = hit ? nz : 0.0f;
    l.gx[k] = m[0] * gx + m[1] * gy + m[2] * gz;
    l.gy[k] = m[3] * gx + m[4] * gy + m[5] * gz;
    l.gz[k] = m[6] * gx + m[7] * gy + m[8] * gz;
    l.sx[k] = l.gx[k], l.sy[k] = l.gy[k], l.sz[k] = l.gz[k];
  }
}

// Stores of one packet into a tile's arrays (padded to whole packets).
TOF_LANE_LOOP void store_floats(const float* __restrict lane, float* __restrict out) {
  for (int k = 0; k < kPacket; ++k) out[k] = lane[k];
}
TOF_LANE_LOOP void store_flags(const int32_t* __restrict lane, uint8_t* __restrict out) {
  for (int k = 0; k < kPacket; ++k) out[k] = uint8_t(lane[k]);
}
TOF_LANE_LOOP void store_vectors(const float* __restrict x, const float* __restrict y, const float* __restrict z,
                                 Vec3f* __restrict out) {
  for (int k = 0; k < kPacket; ++k) out[k] = {x[k], y[k], z[k]};
}
// With several illuminators, each one's values are interleaved: [sample * lights + light].
TOF_LANE_LOOP void store_light(const Lanes& __restrict l, int stride, float* __restrict distance,
                               float* __restrict cosine, uint8_t* __restrict visible) {
  for (int k = 0; k < kPacket; ++k) {
    distance[k * stride] = l.light_distance[k];
    cosine[k * stride] = l.light_cos[k];
    visible[k * stride] = uint8_t(l.light_visible[k]);
  }
}

// What gathering a view needs for every packet, worked out once per tile: the camera frame,
// the illuminators as float arrays, and which values to compute.
struct ViewSetup {
  Eigen::Matrix3f cv_to_world;  // OpenCV camera frame -> world
  Eigen::Matrix<float, 3, 3, Eigen::RowMajor> cv_to_world_rows;
  Eigen::Vector3f centre, axis_world;
  int light_count = 0;
  Eigen::Vector3f light_positions[16], light_axes[16];
  float light_cone_cos[16];
  bool light_at_centre[16];
  bool want_lights = false, want_returns = false, want_normals = false, want_points = false;
};

ViewSetup setup_of(const View& view, const EmbreePosedScene& scene) {
  ViewSetup v;
  const Eigen::Matrix3f rig_to_world = view.camera_to_world.orientation.toRotationMatrix().cast<float>();
  v.centre = view.camera_to_world.position.cast<float>();
  // OpenCV camera frame -> world: flip y and z into the rig frame, then rotate.
  v.cv_to_world = rig_to_world;
  v.cv_to_world.col(1) *= -1.0f;
  v.cv_to_world.col(2) *= -1.0f;
  v.axis_world = v.cv_to_world.col(2);
  v.cv_to_world_rows = v.cv_to_world;
  v.light_count = int(view.lights.size());
  if (v.light_count > 16) throw RuntimeError("at most 16 illuminators are supported");
  for (int l = 0; l < v.light_count; ++l) {
    v.light_positions[l] = view.lights[l].position_world.cast<float>();
    v.light_axes[l] = view.lights[l].axis_world.normalized().cast<float>();
    v.light_cone_cos[l] = float(view.lights[l].cone_cos);
    v.light_at_centre[l] = view.lights[l].at_optical_centre;
  }
  const SampleFields fields = view.fields;
  // Light cosines use the shading normal, visibility the geometric one.
  v.want_lights = fields.has(SampleField::lights) && v.light_count > 0;
  // Returns: light paths beyond the direct Lambertian one (path_tracer.h).
  v.want_returns = fields.has(SampleField::returns) && v.light_count > 0 && (view.bounces > 0 || !scene.all_lambertian);
  v.want_normals =
      v.want_lights || v.want_returns || fields.has(SampleField::normal) || fields.has(SampleField::geometric_normal);
  v.want_points =
      v.want_lights || v.want_returns || fields.has(SampleField::position) || fields.has(SampleField::depth_m);
  return v;
}

// The packet's samples off the lens centre (thin lens) get rays through their lens point
// towards where the chief ray meets the plane of focus.
void thin_lens_rays(const ViewSetup& v, const View& view, const SampleBuffer& out,
                    const std::vector<uint8_t>& off_centre, int first, int n, Lanes& lanes, RTCRayHit16& packet) {
  bool any_off = false;
  for (int k = 0; k < kPacket; ++k) {
    const bool off = k < n && off_centre[out.sample[size_t(first + k)]];
    lanes.from_centre[k] = off ? 0 : 1;
    any_off |= off;
  }
  if (!any_off) return;
  for (int k = 0; k < n; ++k) {
    if (lanes.from_centre[k]) continue;
    const PixelSample& ps = (*view.pattern)[out.sample[size_t(first + k)]];
    const ThinLensRay ray = thin_lens_ray(*view.lens, lanes.x[k], lanes.y[k], ps.lens);
    const Eigen::Vector3f o = v.centre + v.cv_to_world * ray.origin, d = v.cv_to_world * ray.direction;
    lanes.ox[k] = o.x(), lanes.oy[k] = o.y(), lanes.oz[k] = o.z();
    lanes.dx[k] = d.x(), lanes.dy[k] = d.y(), lanes.dz[k] = d.z();
    lanes.path_offset[k] = ray.path_offset_m;
    packet.ray.org_x[k] = o.x(), packet.ray.org_y[k] = o.y(), packet.ray.org_z[k] = o.z();
    packet.ray.dir_x[k] = d.x(), packet.ray.dir_y[k] = d.y(), packet.ray.dir_z[k] = d.z();
  }
}

// What each lane's hit instance and triangle say: object, material, reflectivity, normals,
// and (finish_lanes) the point, depth and axis cosine.
void hit_attributes(const ViewSetup& v, const EmbreePosedScene& scene, const RTCRayHit16& packet, int n, Lanes& lanes) {
  // Usually every hit of a packet lies on one instance (then its normal matrix is one value),
  // whose triangles all share one reflectivity and material.
  unsigned shared = RTC_INVALID_GEOMETRY_ID;
  for (int k = 0; k < n && shared == RTC_INVALID_GEOMETRY_ID; ++k)
    if (packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) shared = packet.hit.instID[0][k];
  const bool uniform = shared == RTC_INVALID_GEOMETRY_ID || all_hits_on(packet, n, shared);
  const PosedInstance* only = uniform && shared != RTC_INVALID_GEOMETRY_ID ? &scene.instances[shared] : nullptr;
  if (only && only->reflectivity && only->material_id && only->mesh->normals.empty()) {
    const Eigen::Matrix<float, 3, 3, Eigen::RowMajor> m = only->normal_to_world;
    uniform_hits(lanes, packet, n, only->object_id, *only->reflectivity, *only->material_id, m.data());
    if (v.want_normals || v.want_points) finish_lanes(lanes, v.axis_world.data(), v.centre.data());
    return;
  }
  // Per lane (the per-triangle tables of big meshes miss the cache, so ask for every lane's
  // entries first).
  for (int k = 0; k < n; ++k) {
    if (packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    const PosedInstance& instance = scene.instances[packet.hit.instID[0][k]];
    const unsigned prim = packet.hit.primID[k];
    if (!instance.material_id) __builtin_prefetch(&instance.mesh->triangle_material[prim]);
    if (!instance.reflectivity) __builtin_prefetch(&instance.mesh->triangle_reflectivity[prim]);
    if (!instance.mesh->normals.empty()) __builtin_prefetch(&instance.mesh->triangles[prim]);
  }
  for (int k = 0; k < kPacket; ++k) {
    const bool hit = k < n && packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
    lanes.hit[k] = hit ? 1 : 0;
    if (!hit) {
      for (auto& row : lanes.m) row[k] = 0.0f;
      lanes.gx[k] = lanes.gy[k] = lanes.gz[k] = lanes.sx[k] = lanes.sy[k] = lanes.sz[k] = 0.0f;
      lanes.t[k] = 0.0f;
      lanes.object_id[k] = -1;
      lanes.material_id[k] = 0;
      lanes.reflectivity[k] = 0.0f;
      continue;
    }
    const PosedInstance& instance = scene.instances[packet.hit.instID[0][k]];
    const Mesh& mesh = *instance.mesh;
    const unsigned prim = packet.hit.primID[k];
    lanes.t[k] = packet.ray.tfar[k];
    lanes.object_id[k] = instance.object_id;
    lanes.material_id[k] = instance.material_id ? *instance.material_id : mesh.triangle_material[prim];
    lanes.reflectivity[k] =
        instance.reflectivity ? *instance.reflectivity : mesh.reflectivity_at(prim, packet.hit.u[k], packet.hit.v[k]);
    if (!v.want_normals) continue;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) lanes.m[3 * r + c][k] = instance.normal_to_world(r, c);
    // Embree reports the normal in the instance's object space.
    lanes.gx[k] = packet.hit.Ng_x[k], lanes.gy[k] = packet.hit.Ng_y[k], lanes.gz[k] = packet.hit.Ng_z[k];
    if (mesh.normals.empty()) {
      lanes.sx[k] = lanes.gx[k], lanes.sy[k] = lanes.gy[k], lanes.sz[k] = lanes.gz[k];
    } else {
      const auto& tri = mesh.triangles[prim];
      const Vec3f &n0 = mesh.normals[tri[0]], &n1 = mesh.normals[tri[1]], &n2 = mesh.normals[tri[2]];
      const float b1 = packet.hit.u[k], b2 = packet.hit.v[k], b0 = 1.0f - b1 - b2;
      lanes.sx[k] = b0 * n0.x + b1 * n1.x + b2 * n2.x;
      lanes.sy[k] = b0 * n0.y + b1 * n1.y + b2 * n2.y;
      lanes.sz[k] = b0 * n0.z + b1 * n1.z + b2 * n2.z;
    }
  }
  if (v.want_normals) normals_to_world(lanes);
  if (v.want_normals || v.want_points) finish_lanes(lanes, v.axis_world.data(), v.centre.data());
}

// The packet's values into the buffer at sample `at`, those the view asks for.
void store_samples(SampleFields fields, const EmbreePosedScene& scene, const RTCRayHit16& packet, int n,
                   const Lanes& lanes, size_t at, SampleBuffer& out) {
  store_flags(lanes.hit, &out.hit[at]);
  store_floats(lanes.cos_axis, &out.cos_axis[at]);
  if (fields.has(SampleField::distance_m))
    for (int k = 0; k < kPacket; ++k) out.distance_m[at + k] = lanes.hit[k] ? lanes.t[k] + lanes.path_offset[k] : 0.0f;
  if (fields.has(SampleField::depth_m)) store_floats(lanes.depth, &out.depth_m[at]);
  if (fields.has(SampleField::position)) store_vectors(lanes.px, lanes.py, lanes.pz, &out.position[at]);
  if (fields.has(SampleField::normal)) store_vectors(lanes.sx, lanes.sy, lanes.sz, &out.normal[at]);
  if (fields.has(SampleField::geometric_normal)) store_vectors(lanes.gx, lanes.gy, lanes.gz, &out.geometric_normal[at]);
  if (fields.has(SampleField::object_id)) std::memcpy(&out.object_id[at], lanes.object_id, sizeof lanes.object_id);
  if (fields.has(SampleField::part_id))
    for (int k = 0; k < kPacket; ++k) {
      int32_t part = -1;
      if (k < n && packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
        const Mesh& mesh = *scene.instances[packet.hit.instID[0][k]].mesh;
        part = mesh.triangle_part.empty() ? 0 : int32_t(mesh.triangle_part[packet.hit.primID[k]]);
      }
      out.part_id[at + size_t(k)] = part;
    }
  if (fields.has(SampleField::material_id))
    std::memcpy(&out.material_id[at], lanes.material_id, sizeof lanes.material_id);
  if (fields.has(SampleField::instance))
    for (int k = 0; k < kPacket; ++k)
      out.instance[at + size_t(k)] =
          k < n && packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID ? int32_t(packet.hit.instID[0][k]) : -1;
  if (fields.has(SampleField::reflectivity)) store_floats(lanes.reflectivity, &out.reflectivity[at]);
}

// Each hit's further light paths (path_tracer.h) into out.returns.
void trace_returns(PathTracer<EmbreePosedScene>& tracer, const RTCRayHit16& packet, int n, const Lanes& lanes,
                   size_t at, SampleBuffer& out) {
  for (int k = 0; k < n; ++k) {
    if (lanes.hit[k]) {
      CameraHit hit;
      hit.point = {lanes.px[k], lanes.py[k], lanes.pz[k]};
      hit.geometric_normal = {lanes.gx[k], lanes.gy[k], lanes.gz[k]};
      hit.shading_normal = {lanes.sx[k], lanes.sy[k], lanes.sz[k]};
      hit.wo = -Eigen::Vector3f(lanes.dx[k], lanes.dy[k], lanes.dz[k]);
      hit.instance = packet.hit.instID[0][k];
      hit.prim = packet.hit.primID[k];
      hit.reflectivity = lanes.reflectivity[k];
      hit.camera_path_m = lanes.t[k] + lanes.path_offset[k];
      hit.pixel = out.pixel[at + size_t(k)];
      hit.sample = out.sample[at + size_t(k)];
      tracer.trace(hit, out.returns);
    }
    out.return_begin[at + size_t(k) + 1] = uint32_t(out.returns.size());
  }
}

// Each illuminator's distance, cosine (times its profile) and visibility per hit, with a
// packet of shadow rays for an illuminator away from the optical centre. Returns the shadow
// rays cast.
uint64_t direct_light(const ViewSetup& v, const View& view, const EmbreePosedScene& scene, const RTCRayHit16& packet,
                      int n, size_t at, Lanes& lanes, SampleBuffer& out) {
  // Shadow rays fan out from the hit points: no coherence to promise. (Embree 3.13 hangs in
  // rtcOccluded16 with the coherent flag on packets like these.)
  RTCIntersectContext incoherent;
  rtcInitIntersectContext(&incoherent);
  alignas(64) RTCRay16 shadow;
  alignas(64) int shadow_valid[kPacket];
  uint64_t shadow_count = 0;
  for (int l = 0; l < v.light_count; ++l) {
    light_lanes(lanes, v.light_positions[l].data(), v.light_at_centre[l] ? 1 : 0, v.light_axes[l].data(),
                v.light_cone_cos[l]);
    // A profile scales the light towards each point (its cosine carries the factor into the
    // radiometry) and lights nothing where it is zero.
    if (view.lights[l].profile)
      for (int k = 0; k < kPacket; ++k) {
        if (!lanes.light_visible[k]) continue;
        const Eigen::Vector3f p(lanes.px[k], lanes.py[k], lanes.pz[k]);
        const Eigen::Vector3f towards = (p - v.light_positions[l]).normalized();
        const float factor = view.lights[l].emission(towards);
        lanes.light_cos[k] *= factor;
        if (!(factor > 0)) lanes.light_visible[k] = 0;
      }
    if (view.shadows && !v.light_at_centre[l]) {
      bool any = false;
      for (int k = 0; k < kPacket; ++k) {
        if (!lanes.light_visible[k]) {
          shadow_valid[k] = 0;
          continue;
        }
        any = true;
        shadow_valid[k] = -1;
        const float d = lanes.light_distance[k];
        const Eigen::Vector3f p(lanes.px[k], lanes.py[k], lanes.pz[k]);
        const Eigen::Vector3f dir = (v.light_positions[l] - p) / d;
        // Leave the surface by a small distance that scales with the scene, along the normal.
        const float offset = 1e-4f * std::max(1.0f, d);
        shadow.org_x[k] = p.x() + lanes.gx[k] * offset;
        shadow.org_y[k] = p.y() + lanes.gy[k] * offset;
        shadow.org_z[k] = p.z() + lanes.gz[k] * offset;
        shadow.dir_x[k] = dir.x();
        shadow.dir_y[k] = dir.y();
        shadow.dir_z[k] = dir.z();
        shadow.tnear[k] = 0.0f;
        shadow.tfar[k] = d * (1.0f - 1e-4f);
        shadow.mask[k] = 0xFFFFFFFF;
        shadow.time[k] = 0.0f;
        shadow.flags[k] = 0;
      }
      if (any) {
        rtcOccluded16(shadow_valid, scene.top, &incoherent, &shadow);
        for (int k = 0; k < kPacket; ++k) shadow_count += shadow_valid[k] != 0;
        for (int k = 0; k < kPacket; ++k)
          if (shadow_valid[k] && shadow.tfar[k] == -std::numeric_limits<float>::infinity()) lanes.light_visible[k] = 0;
      }
    }
    const size_t slot = at * size_t(v.light_count) + size_t(l);
    store_light(lanes, v.light_count, &out.light_distance_m[slot], &out.light_cos[slot], &out.light_visible[slot]);
  }
  if (!scene.all_lambertian)  // other materials' direct light is a return, not Lambert's law
    for (int k = 0; k < n; ++k)
      if (lanes.hit[k] && !scene.instances[packet.hit.instID[0][k]].surface_of(packet.hit.primID[k]).lambertian)
        std::fill_n(&out.light_visible[(at + size_t(k)) * size_t(v.light_count)], v.light_count, uint8_t(0));
  return shadow_count;
}

}  // namespace

// One tile: camera rays in packets of 16 (pinhole, or through the thin lens), then per packet
// the hits' attributes, the stores, further light paths and the direct light.
void EmbreeRenderer::gather(const View& view, const Tile& tile, SampleBuffer& out) const {
  set_tracing_float_mode();
  out.resize(tile.pixel_count() * view.pattern->count(), int(view.lights.size()), view.fields);
  if (!view.scene) throw std::logic_error("View without a posed scene");
  const auto& scene = static_cast<const EmbreePosedScene&>(*view.scene);
  const ViewSetup v = setup_of(view, scene);
  std::optional<PathTracer<EmbreePosedScene>> tracer;
  if (v.want_returns) {
    std::vector<PathLight> path_lights;
    for (const LightPlacement& light : view.lights) path_lights.push_back({light.position_world.cast<float>(), &light});
    tracer.emplace(scene, std::move(path_lights),
                   PathSettings{view.bounces, view.indirect_samples, view.path_key, view.temporal_index});
    out.return_begin.assign(size_t(out.count) + 1, 0u);
  }

  // Every sample's pixel, pattern index, weight and point on the z = 1 image plane, for the
  // whole tile, before any packet (the lens's part: camera_rays.h).
  thread_local TileSamples plane;
  tile_samples(*view.lens, *view.pattern, tile, out.pixel.size(), out.pixel.data(), out.sample.data(),
               out.weight.data(), plane);
  if (!plane.area_scale.empty()) out.pixel_area_scale = plane.area_scale;

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // neighbouring samples of one tile
  alignas(64) RTCRayHit16 packet;
  alignas(64) int valid[kPacket];
  Lanes lanes;
  for (int k = 0; k < kPacket; ++k) lanes.from_centre[k] = 1;
  const bool thin = view.lens->thin_lens();
  const int total = out.count;
  uint64_t shadow_count = 0;
  for (int first = 0; first < total; first += kPacket) {
    const int n = std::min(kPacket, total - first);
    pinhole_rays(lanes, packet, valid, n, &plane.x[size_t(first)], &plane.y[size_t(first)], v.cv_to_world_rows.data(),
                 v.centre.data());
    if (thin) thin_lens_rays(v, view, out, plane.off_centre, first, n, lanes, packet);
    rtcIntersect16(valid, scene.top, &context, &packet);
    hit_attributes(v, scene, packet, n, lanes);
    const size_t at = size_t(first);
    store_samples(view.fields, scene, packet, n, lanes, at, out);
    if (tracer) trace_returns(*tracer, packet, n, lanes, at, out);
    if (v.want_lights) shadow_count += direct_light(v, view, scene, packet, n, at, lanes, out);
  }
  impl_->camera_rays.fetch_add(uint64_t(total), std::memory_order_relaxed);
  impl_->shadow_rays.fetch_add(shadow_count + (tracer ? tracer->shadow_rays() : 0), std::memory_order_relaxed);
  if (tracer) impl_->indirect_rays.fetch_add(tracer->indirect_rays(), std::memory_order_relaxed);
}

}  // namespace tof
