#pragma once
// EmbreeRenderer's posed scene: one Embree instance per object, posed for one time. The top
// level holds instances only, so posing is an instance-transform update plus a top-level build
// over a handful of boxes. It answers the path tracer's two ray queries (traced_scene.h) with
// single Embree rays; they are inline so that they inline into the tracer's loops. Private to
// src/render.
#include <embree3/rtcore.h>

#include <limits>

#include "path_tracer.h"
#include "tof/render/renderer.h"
#include "traced_scene.h"

namespace tof {

struct EmbreePosedScene final : PosedScene, TracedScene {
  RTCScene top = nullptr;

  bool first_hit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit& hit) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    rh.ray.org_x = origin.x(), rh.ray.org_y = origin.y(), rh.ray.org_z = origin.z();
    rh.ray.dir_x = direction.x(), rh.ray.dir_y = direction.y(), rh.ray.dir_z = direction.z();
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xFFFFFFFF;
    rh.ray.time = 0.0f;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(top, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    hit.instance = rh.hit.instID[0], hit.prim = rh.hit.primID;
    hit.t = rh.ray.tfar, hit.u = rh.hit.u, hit.v = rh.hit.v;
    hit.geometric_normal_object = Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    return true;
  }

  bool occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float max_t) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray;
    ray.org_x = origin.x(), ray.org_y = origin.y(), ray.org_z = origin.z();
    ray.dir_x = direction.x(), ray.dir_y = direction.y(), ray.dir_z = direction.z();
    ray.tnear = 0.0f;
    ray.tfar = max_t;
    ray.mask = 0xFFFFFFFF;
    ray.time = 0.0f;
    ray.flags = 0;
    rtcOccluded1(top, &context, &ray);
    return ray.tfar == -std::numeric_limits<float>::infinity();
  }

  ~EmbreePosedScene() override {
    if (top) rtcReleaseScene(top);
  }
};

extern template class PathTracer<EmbreePosedScene>;  // in embree_scene.cpp

}  // namespace tof
