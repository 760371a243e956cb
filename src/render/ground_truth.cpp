#include "tof/render/ground_truth.h"

namespace tof {

SampleFields GroundTruthImage::fields() {
  return SampleFields::none()
      .add(SampleField::distance_m)
      .add(SampleField::depth_m)
      .add(SampleField::normal)
      .add(SampleField::object_id)
      .add(SampleField::part_id)
      .add(SampleField::reflectivity);
}

GroundTruthImage::GroundTruthImage(Frame& frame, const Lens& lens, const Pose& camera_to_world)
    : world_to_rig_(camera_to_world.orientation.toRotationMatrix().transpose()) {
  const int w = lens.intrinsics().width, h = lens.intrinsics().height;
  // fill() sets every pixel (each has its centre sample), so the channels start unfilled.
  distance_ = frame.add_to_fill(channel::gt_distance, w, h);
  depth_ = frame.add_to_fill(channel::gt_depth, w, h);
  normal_ = frame.add_to_fill(channel::gt_normal, w, h);
  object_id_ = frame.add_to_fill(channel::object_id, w, h);
  part_id_ = frame.add_to_fill(channel::part_id, w, h);
  reflectivity_ = frame.add_to_fill(channel::reflectivity, w, h);
}

void GroundTruthImage::fill(const SampleBuffer& b) {
  for (int i = 0; i < b.count; ++i) {
    const size_t p = size_t(b.pixel[i]);
    if (!b.hit[i]) {
      distance_[p] = depth_[p] = reflectivity_[p] = 0.0f;
      normal_[3 * p] = normal_[3 * p + 1] = normal_[3 * p + 2] = 0.0f;
      object_id_[p] = part_id_[p] = -1;
      continue;
    }
    const Vec3f& n = b.normal[i];
    const Eigen::Vector3d n_cv = rig_to_opencv(world_to_rig_ * Eigen::Vector3d(n.x, n.y, n.z));
    distance_[p] = b.distance_m[i];
    depth_[p] = b.depth_m[i];
    normal_[3 * p] = float(n_cv.x());
    normal_[3 * p + 1] = float(n_cv.y());
    normal_[3 * p + 2] = float(n_cv.z());
    object_id_[p] = b.object_id[i];
    part_id_[p] = b.part_id[i];
    reflectivity_[p] = b.reflectivity[i];
  }
}

Frame render_ground_truth(const Renderer& renderer, const View& view) {
  const SamplePattern centre = SamplePattern::centre();
  View gt = view;
  gt.pattern = &centre;
  gt.fields = GroundTruthImage::fields();
  // The centre sample's lens point is the lens centre: a thin lens then traces the chief ray.
  Frame frame;
  GroundTruthImage image(frame, *view.lens, view.camera_to_world);
  gather_image(renderer, gt, [&](const Tile&, const SampleBuffer& b) { image.fill(b); });
  return frame;
}

}  // namespace tof
