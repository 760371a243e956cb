// exr: one multi-channel OpenEXR file per frame, OUTDIR/exr/<frame:06d>.exr, every selected
// channel as a float channel of the npy name (vectors as name.X, name.Y, name.Z). By default
// 32-bit and ZIP-compressed (lossless, zlib level 1); options choose 16-bit floats and the
// compression (docs/output.md).
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfFramesPerSecond.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>

#include <fmt/format.h>

#include <stdexcept>
#include <utility>
#include <vector>

#include "tof/core/error.h"
#include "tof/io/atomic_file.h"
#include "tof/core/channels.h"
#include "tof/io/format.h"

namespace tof {
namespace {

// OpenEXR's compressions by the names the option takes.
// In the order --help lists them, the default first.
const std::vector<std::pair<std::string, Imf::Compression>>& compressions() {
  static const std::vector<std::pair<std::string, Imf::Compression>> by_name = {
      {"zip", Imf::ZIP_COMPRESSION},   {"none", Imf::NO_COMPRESSION},   {"rle", Imf::RLE_COMPRESSION},
      {"zips", Imf::ZIPS_COMPRESSION}, {"piz", Imf::PIZ_COMPRESSION},   {"pxr24", Imf::PXR24_COMPRESSION},
      {"b44", Imf::B44_COMPRESSION},   {"b44a", Imf::B44A_COMPRESSION}, {"dwaa", Imf::DWAA_COMPRESSION},
      {"dwab", Imf::DWAB_COMPRESSION}};
  return by_name;
}

// The compression the option names (resolve_format_options has checked the name).
Imf::Compression compression_named(const std::string& name) {
  for (const auto& [n, c] : compressions())
    if (n == name) return c;
  throw std::logic_error("unknown EXR compression " + name);
}

std::vector<std::string> compression_names() {
  std::vector<std::string> names;
  for (const auto& [n, c] : compressions()) names.push_back(n);
  return names;
}

class Exr final : public OutputFormat {
 public:
  Exr(ExportContext context, const FormatOptions& options)
      : c_(std::move(context)),
        half_(options.at("pixel_type") == "half"),
        compression_(compression_named(options.at("compression"))),
        zip_level_(std::stoi(options.at("zip_level"))) {}
  std::vector<std::string> folders() const override { return {"exr"}; }
  std::vector<std::string> files(int frame_index) const override { return {frame_file("exr", frame_index, "exr")}; }

  void write(const Frame& frame) const override {
    const Channel& first = frame.channels.at(c_.channels.front());
    const int w = first.width, h = first.height;
    Imf::Header header(w, h);
    header.compression() = compression_;
    // zlib's fastest level by default: the files are ~10% larger than at the default level and
    // written several times faster, so that export keeps up with rendering (docs/performance.md).
    header.zipCompressionLevel() = zip_level_;
    describe_camera(header, frame.index);
    Imf::FrameBuffer buffer;
    // Integer channels (object_id, valid) become floats: exact for every value they take.
    std::vector<std::vector<float>> converted;
    converted.reserve(c_.channels.size());
    // 16-bit floats (pixel_type = half) for the float channels; the integer ones stay 32-bit
    // floats, exact for every id.
    std::vector<std::vector<Imath::half>> halves;
    halves.reserve(c_.channels.size());
    for (const auto& name : c_.channels) {
      const Channel& channel = frame.channels.at(name);
      // An image per component would be one layer per bin for a transient: it is left out of
      // EXR (docs/output.md) and written as npy.
      if (channel.components < 1 || channel.components > 3) continue;
      const float* values = nullptr;
      if (channel.dtype == DType::f32) {
        values = channel.data<float>();
      } else {
        auto& f = converted.emplace_back(channel.element_count());
        for (size_t i = 0; i < f.size(); ++i)
          f[i] = channel.dtype == DType::i32 ? float(channel.data<int32_t>()[i]) : float(channel.data<uint8_t>()[i]);
        values = f.data();
      }
      const bool as_half = half_ && channel.dtype == DType::f32;
      const Imath::half* half_values = nullptr;
      if (as_half) {
        auto& h = halves.emplace_back(channel.element_count());
        for (size_t i = 0; i < h.size(); ++i) h[i] = Imath::half(values[i]);
        half_values = h.data();
      }
      static const char* kComponents[] = {".X", ".Y", ".Z"};
      for (int k = 0; k < channel.components; ++k) {
        const std::string exr_name = channel.components == 1 ? name : name + kComponents[k];
        header.channels().insert(exr_name, Imf::Channel(as_half ? Imf::HALF : Imf::FLOAT));
        if (auto info = describe_channel(name)) {
          const std::string unit = info->unit == "electrons" ? c_.phase_unit : info->unit;
          if (!unit.empty()) header.insert("tofsim.unit." + exr_name, Imf::StringAttribute(unit));
        }
        if (as_half) {
          const size_t x_stride = sizeof(Imath::half) * size_t(channel.components);
          buffer.insert(exr_name,
                        Imf::Slice(Imf::HALF, reinterpret_cast<char*>(const_cast<Imath::half*>(half_values + k)),
                                   x_stride, x_stride * size_t(w)));
          continue;
        }
        const size_t x_stride = sizeof(float) * size_t(channel.components);
        buffer.insert(exr_name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(values + k)),
                                           x_stride, x_stride * size_t(w)));
      }
    }
    const std::string path = c_.root + "/" + frame_file("exr", frame.index, "exr");
    AtomicFile file(path);
    try {
      // Straight into the file (no copy in memory); no OpenEXR threads: frames are already
      // written in parallel.
      Imf::OutputFile exr(file.temporary_path().c_str(), header, 0);
      exr.setFrameBuffer(buffer);
      exr.writePixels(h);
    } catch (const std::exception& e) {
      // OpenEXR's message names the temporary file and the system's reason (e.g. "No space left").
      throw RuntimeError(fmt::format("{}: cannot write: {}", path, e.what()));
    }
    file.commit();
  }

 private:
  // The camera in the header, so that a file stands alone (docs/output.md, "EXR headers"):
  // intrinsics and distortion (OpenCV model), the frame's times, its pose, the frame rate.
  void describe_camera(Imf::Header& header, int frame_index) const {
    header.insert("tofsim.frame", Imf::IntAttribute(frame_index));
    if (c_.lens) {
      const Intrinsics& k = c_.lens->intrinsics();
      header.insert("tofsim.fx", Imf::DoubleAttribute(k.fx));
      header.insert("tofsim.fy", Imf::DoubleAttribute(k.fy));
      header.insert("tofsim.cx", Imf::DoubleAttribute(k.cx));
      header.insert("tofsim.cy", Imf::DoubleAttribute(k.cy));
      const std::vector<std::string> names = k.distortion_names();
      header.insert("tofsim.distortionModel", Imf::StringAttribute(word_of(k.distortion_model)));
      for (size_t i = 0; i < names.size(); ++i)
        header.insert("tofsim." + names[i], Imf::DoubleAttribute(k.distortion[i]));
      header.insert("tofsim.units",
                    Imf::StringAttribute("distances and depths in metres, times in seconds, focal "
                                         "lengths and principal point in pixels (pixel centres at "
                                         "integer coordinates), camera frame x right, y down, z forward"));
    }
    if (c_.frame_rate_hz > 0) Imf::addFramesPerSecond(header, Imf::guessExactFps(c_.frame_rate_hz));
    if (!c_.camera_of) return;
    const FrameCamera camera = c_.camera_of(frame_index);
    header.insert("tofsim.frameStartTime_s", Imf::DoubleAttribute(camera.start_time_s));
    header.insert("tofsim.groundTruthTime_s", Imf::DoubleAttribute(camera.gt_time_s));
    // Column vectors, row-major: p_world = M p_camera (OpenCV camera frame).
    Imath::M44d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[r][c] = camera.camera_to_world(r, c);
    header.insert("tofsim.cameraToWorld", Imf::M44dAttribute(m));
    // OpenEXR's standard worldToCamera: row vectors (p' = p M), a camera frame with x right,
    // y up and z along the view.
    Eigen::Matrix4d flip = Eigen::Matrix4d::Identity();
    flip(1, 1) = -1;  // OpenCV's y down -> up; z forward stays
    const Eigen::Matrix4d world_to_camera = flip * camera.camera_to_world.inverse();
    Imath::M44f w;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) w[r][c] = float(world_to_camera(c, r));
    Imf::addWorldToCamera(header, w);
  }

  ExportContext c_;
  bool half_;
  Imf::Compression compression_;
  int zip_level_;
};

}  // namespace

FormatInfo exr_format() {
  return {"exr",
          "OUTDIR/exr/<frame>.exr: every selected channel as a float channel of the same name (name.X/.Y/.Z; not the "
          "transient)",
          [](const ExportContext& c, const FormatOptions& options) { return std::make_unique<Exr>(c, options); },
          {{.name = "pixel_type",
            .default_value = "float",
            .values = {"float", "half"},
            .summary = "float: 32-bit; half: 16-bit floats for the float channels (11 significant bits: about 1 mm "
                       "at 2 m, 4 mm at 8 m; ids and valid stay exact 32-bit)"},
           {.name = "compression",
            .default_value = "zip",
            .values = compression_names(),
            .summary = "OpenEXR's compression; zip, zips, piz, rle and none are lossless, pxr24 (float to 24 bits), "
                       "b44/b44a and dwaa/dwab (half channels) are lossy"},
           {.name = "zip_level",
            .default_value = "1",
            .min = 1,
            .max = 9,
            .summary = "zlib level of zip and zips compression: 1 fastest, 9 smallest"}}};
}

}  // namespace tof
