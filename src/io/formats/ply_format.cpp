// ply: the valid pixels as a point cloud, OUTDIR/points/<frame>.ply, binary little-endian,
// float x y z in metres in the OpenCV camera frame (x right, y down, z forward) and a float
// amplitude. A pixel's point lies at its measured radial distance along its ray through the
// lens (distortion undone), so it is what a user of the camera would reconstruct.
#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include "tof/core/error.h"
#include "tof/io/atomic_file.h"
#include "tof/io/format.h"
#include "tof/core/channel_id.h"

namespace tof {
namespace {

class Ply final : public OutputFormat {
 public:
  explicit Ply(ExportContext context) : c_(std::move(context)) {
    // Unit ray of every pixel, once.
    const Intrinsics& k = c_.lens->intrinsics();
    rays_.resize(size_t(k.width) * k.height);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) {
        const Eigen::Vector2d xy = c_.lens->undistort_pixel(u, v);
        rays_[size_t(v) * k.width + u] = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized().cast<float>();
      }
  }
  std::vector<std::string> folders() const override { return {"points"}; }
  std::vector<std::string> files(int frame_index) const override { return {frame_file("points", frame_index, "ply")}; }

  void write(const Frame& frame) const override {
    const float* distance = frame.at(channel::distance);
    const float* amplitude = frame.at(channel::amplitude);
    const uint8_t* valid = frame.at(channel::valid);
    std::string body;
    size_t points = 0;
    for (size_t i = 0; i < rays_.size(); ++i) {
      if (!valid[i]) continue;
      const float values[4] = {rays_[i].x() * distance[i], rays_[i].y() * distance[i], rays_[i].z() * distance[i],
                               amplitude[i]};
      body.append(reinterpret_cast<const char*>(values), sizeof values);  // x86-64: little-endian
      ++points;
    }
    const std::string header = fmt::format(
        "ply\nformat binary_little_endian 1.0\ncomment tofsim frame {}: valid pixels, OpenCV camera frame, metres\n"
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float amplitude\n"
        "end_header\n",
        frame.index, points);
    write_file_atomically(c_.root + "/" + frame_file("points", frame.index, "ply"), header + body);
  }

 private:
  ExportContext c_;
  std::vector<Eigen::Vector3f> rays_;
};

}  // namespace

FormatInfo ply_format() {
  return {"ply", "OUTDIR/points/<frame>.ply: valid pixels as points (x y z, m, OpenCV camera frame) with amplitude",
          [](const ExportContext& c, const FormatOptions&) {
            for (const char* name : {channel::distance.name, channel::amplitude.name, channel::valid.name})
              if (std::find(c.available.begin(), c.available.end(), name) == c.available.end())
                throw InputError(
                    fmt::format("--format ply needs the {} channel, which this scene's pipeline does "
                                "not write",
                                name));
            return std::make_unique<Ply>(c);
          }};
}

}  // namespace tof
