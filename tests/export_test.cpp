// Output formats read back with their own libraries' readers, the background writer, and
// the progress line.
#include <gtest/gtest.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfDoubleAttribute.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <atomic>
#include <regex>
#include <sstream>
#include <cmath>
#include <map>
#include <chrono>
#include <filesystem>
#include <thread>

#include "test_util.h"
#include "tof/core/error.h"
#include "tof/io/background_writer.h"
#include "tof/io/colour_map.h"
#include "tof/io/output.h"
#include "tof/io/progress.h"
#include "tof/simulator.h"

using namespace tof;

namespace {

Frame test_frame(int index) {
  Frame f;
  f.index = index;
  float* distance = f.add("distance", DType::f32, 4, 3).data<float>();
  int32_t* id = f.add("object_id", DType::i32, 4, 3).data<int32_t>();
  uint8_t* valid = f.add("valid", DType::u8, 4, 3).data<uint8_t>();
  float* normal = f.add("gt_normal", DType::f32, 4, 3, 3).data<float>();
  for (int i = 0; i < 12; ++i) {
    distance[i] = 1.0f + 0.125f * float(i);
    id[i] = i % 3 - 1;
    valid[i] = uint8_t(i % 2);
    for (int k = 0; k < 3; ++k) normal[3 * i + k] = float(i) + 0.25f * float(k);
  }
  return f;
}

// Everything written to a temporary file; closes it.
std::string contents(std::FILE* f) {
  std::rewind(f);
  std::string text;
  char buffer[256];
  for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) text.append(buffer, n);
  std::fclose(f);
  return text;
}

}  // namespace

TEST(Exr, EveryChannelReadsBackWithOpenExrsReader) {
  test::TempDir dir;
  const std::vector<std::string> channels = {"distance", "object_id", "valid", "gt_normal"};
  OutputDirectory out(ExportContext{dir.path(), channels, channels}, {"exr"});
  out.prepare();
  out.write_frame(test_frame(7));
  ASSERT_EQ(out.frame_files(7), std::vector<std::string>{"exr/000007.exr"});
  EXPECT_TRUE(out.frame_complete(7));

  Imf::InputFile file((dir.path() + "/exr/000007.exr").c_str());
  const Imath::Box2i window = file.header().dataWindow();
  ASSERT_EQ(window.max.x - window.min.x + 1, 4);
  ASSERT_EQ(window.max.y - window.min.y + 1, 3);
  std::vector<std::string> names;
  for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
    names.push_back(it.name());
    EXPECT_EQ(it.channel().type, Imf::FLOAT) << it.name();
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names,
            (std::vector<std::string>{"distance", "gt_normal.X", "gt_normal.Y", "gt_normal.Z", "object_id", "valid"}));
  std::map<std::string, std::vector<float>> values;
  Imf::FrameBuffer buffer;
  for (const auto& n : names) {
    values[n].resize(12);
    buffer.insert(n,
                  Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(values[n].data()), sizeof(float), 4 * sizeof(float)));
  }
  file.setFrameBuffer(buffer);
  file.readPixels(window.min.y, window.max.y);
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(values["distance"][i], 1.0f + 0.125f * float(i));
    EXPECT_EQ(values["object_id"][i], float(i % 3 - 1));
    EXPECT_EQ(values["valid"][i], float(i % 2));
    EXPECT_EQ(values["gt_normal.X"][i], float(i));
    EXPECT_EQ(values["gt_normal.Y"][i], float(i) + 0.25f);
    EXPECT_EQ(values["gt_normal.Z"][i], float(i) + 0.5f);
  }
}

// pixel_type = half: float channels as 16-bit floats (each value the nearest half, so within
// 2^-11 of it relatively), integer channels still exact 32-bit floats; the compression chosen.
TEST(Exr, HalfPixelsAndTheChosenCompression) {
  test::TempDir dir;
  const std::vector<std::string> channels = {"distance", "object_id", "valid", "gt_normal"};
  ExportContext context{dir.path(), channels, channels};
  context.format_options = {"exr.pixel_type=half", "exr.compression=piz"};
  OutputDirectory out(context, {"exr"});
  out.prepare();
  Frame frame = test_frame(2);
  float* distance = frame.channels.at("distance").data<float>();
  for (int i = 0; i < 12; ++i) distance[i] = 1.0f + 0.1f * float(i) + 1e-4f;  // not halves
  out.write_frame(frame);
  Imf::InputFile file((dir.path() + "/exr/000002.exr").c_str());
  EXPECT_EQ(file.header().compression(), Imf::PIZ_COMPRESSION);
  for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
    const std::string name = it.name();
    const bool integer = name == "object_id" || name == "valid";
    EXPECT_EQ(it.channel().type, integer ? Imf::FLOAT : Imf::HALF) << name;
  }
  std::map<std::string, std::vector<float>> values;
  Imf::FrameBuffer buffer;
  for (const char* n : {"distance", "object_id", "gt_normal.Y"}) {
    values[n].resize(12);
    buffer.insert(n, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(values[n].data()), sizeof(float),
                                4 * sizeof(float)));  // OpenEXR converts half to float
  }
  file.setFrameBuffer(buffer);
  file.readPixels(0, 2);
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(values["distance"][i], float(Imath::half(distance[i])));
    EXPECT_NEAR(values["distance"][i], distance[i], std::ldexp(distance[i], -11));
    EXPECT_NE(values["distance"][i], distance[i]) << "the test values are not halves";
    EXPECT_EQ(values["object_id"][i], float(i % 3 - 1));
    EXPECT_EQ(values["gt_normal.Y"][i], float(i) + 0.25f);  // a half exactly
  }
}

TEST(OutputDirectory, FormatOptionsAreCheckedAgainstTheFormatsDeclarations) {
  auto error_of = [](const std::vector<std::string>& formats, const std::vector<std::string>& options) {
    return test::input_error_of([&] { resolve_format_options(formats, options); });
  };
  EXPECT_EQ(resolve_format_options({"exr"}, {}).at("exr").at("pixel_type"), "float");
  EXPECT_EQ(resolve_format_options({"exr", "npz"}, {"npz.compression_level=9"}).at("npz").at("compression_level"), "9");
  EXPECT_EQ(
      error_of({"exr"}, {"exr.pixel_typ=half"}),
      "error: --format-option exr.pixel_typ=half: exr has no option 'pixel_typ' (did you mean 'pixel_type'?); it has: "
      "pixel_type, compression, zip_level");
  EXPECT_EQ(
      error_of({"exr"}, {"exr.compression=zap"}),
      "error: --format-option exr.compression=zap: exr.compression must be one of zip, none, rle, zips, piz, pxr24, "
      "b44, b44a, dwaa, dwab (did you mean 'zip'?)");
  EXPECT_EQ(error_of({"exr"}, {"exr.zip_level=0"}),
            "error: --format-option exr.zip_level=0: exr.zip_level must be an integer in [1, 9]");
  EXPECT_EQ(error_of({"npy"}, {"exr.pixel_type=half"}),
            "error: --format-option exr.pixel_type=half: format exr is not written (add it to --format)");
  EXPECT_EQ(error_of({"npy"}, {"npy.level=1"}), "error: --format-option npy.level=1: npy has no options");
  EXPECT_EQ(error_of({"npy"}, {"pixel_type=half"}),
            "error: --format-option pixel_type=half: expected FORMAT.KEY=VALUE, e.g. exr.pixel_type=half");
  // Only what differs from the defaults identifies a run.
  EXPECT_EQ(non_default_format_options(resolve_format_options({"exr"}, {"exr.compression=zip", "exr.zip_level=4"})),
            (std::map<std::string, std::string>{{"exr.zip_level", "4"}}));
}

TEST(OutputDirectory, UnknownOrUnservableFormatsAreBadInput) {
  test::TempDir dir;
  const std::vector<std::string> channels = {"amplitude"};
  EXPECT_THROW(OutputDirectory(ExportContext{dir.path(), channels, channels}, {"tif"}), InputError);
  EXPECT_THROW(OutputDirectory(ExportContext{dir.path(), channels, channels}, {"png16"}), InputError);
  EXPECT_THROW(OutputDirectory(ExportContext{dir.path(), channels, channels}, {"ply"}), InputError);
  EXPECT_THROW(OutputDirectory(ExportContext{dir.path(), channels, channels}, {}), InputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(BackgroundWriter, WritesEveryFrameWithABoundedQueue) {
  std::atomic<int> queued{0}, most_waiting{0}, written{0};
  {
    BackgroundWriter writer(
        [&](const Frame&) {
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
          --queued;
          ++written;
        },
        2, 3);
    for (int i = 0; i < 40; ++i) {
      Frame f;
      f.index = i;
      writer.push(std::move(f));
      const int now = ++queued;
      if (now > most_waiting) most_waiting = now;
    }
    writer.finish();
    EXPECT_EQ(writer.written(), 40);
  }
  EXPECT_EQ(written.load(), 40);
  // At most `capacity` waiting plus one in the hands of each writer (and the one just pushed).
  EXPECT_LE(most_waiting.load(), 3 + 2 + 1);
}

TEST(BackgroundWriter, TheFirstErrorStopsWritingAndIsReported) {
  std::atomic<int> written{0};
  BackgroundWriter writer(
      [&](const Frame& f) {
        if (f.index == 3) throw RuntimeError("disk full");
        ++written;
      },
      1, 1);
  bool thrown = false;
  try {
    for (int i = 0; i < 100; ++i) {
      Frame f;
      f.index = i;
      writer.push(std::move(f));
    }
    writer.finish();
  } catch (const RuntimeError& e) {
    thrown = true;
    EXPECT_STREQ(e.what(), "disk full");
  }
  EXPECT_TRUE(thrown);
  EXPECT_EQ(written.load(), 3);  // frames 0, 1, 2; nothing after the failure
  EXPECT_THROW(writer.finish(), RuntimeError);
}

namespace {

// A progress line's numbers: frames done and in all, frames per second, ETA in seconds
// (from "S s", "M:SS" or "H:MM:SS").
struct ProgressLine {
  int done = -1, total = -1;
  double rate = -1, eta_s = -1;
};

ProgressLine parse_progress(const std::string& line) {
  static const std::regex form(
      R"(tofsim: (\d+)/(\d+) frames, ([0-9.]+) frames/s, ETA (?:(\d+) s|(?:(\d+):)?(\d+):(\d+)))");
  std::smatch m;
  ProgressLine p;
  if (!std::regex_match(line, m, form)) return p;
  p.done = std::stoi(m[1]), p.total = std::stoi(m[2]), p.rate = std::stod(m[3]);
  p.eta_s = m[4].matched ? std::stod(m[4])
                         : (m[5].matched ? 3600.0 * std::stod(m[5]) : 0.0) + 60.0 * std::stod(m[6]) + std::stod(m[7]);
  return p;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

// Off a terminal: a line when the interval has passed and one at the end, never one per frame,
// each with the frames done, the rate and an ETA that agree with the clock. On a terminal: one
// live line, redrawn in place.
TEST(Progress, OneLineEveryIntervalOffATerminalAndALiveLineOnOne) {
  double now = 100.0;
  std::FILE* log = std::tmpfile();
  {
    Progress p(
        10, false, log, [&] { return now; }, 5.0);
    for (int i = 0; i < 10; ++i) {
      now += 1.0;  // one frame a second
      p.frame_done();
    }
    p.finish();
  }
  const std::vector<std::string> lines = lines_of(contents(log));
  ASSERT_EQ(lines.size(), 2u) << "after 5 s (5 frames) and at the end";
  const ProgressLine half = parse_progress(lines[0]), end = parse_progress(lines[1]);
  EXPECT_EQ(half.done, 5);
  EXPECT_EQ(half.total, 10);
  EXPECT_DOUBLE_EQ(half.rate, 1.0);
  EXPECT_DOUBLE_EQ(half.eta_s, 5.0);  // 5 frames left at 1 frame/s
  EXPECT_EQ(end.done, 10);
  EXPECT_DOUBLE_EQ(end.eta_s, 0.0);

  std::FILE* tty = std::tmpfile();
  now = 0;
  {
    Progress p(200, true, tty, [&] { return now; });
    now = 50;
    p.frame_done();
    p.finish();
  }
  const std::string live = contents(tty);
  ASSERT_EQ(live.rfind("\r\033[K", 0), 0u) << "the line is redrawn in place";
  const ProgressLine slow = parse_progress(lines_of(live.substr(4)).at(0));
  EXPECT_EQ(slow.done, 1);
  EXPECT_DOUBLE_EQ(slow.rate, 0.02);
  EXPECT_NEAR(slow.eta_s, 199 / 0.02, 1.0);  // 199 frames at 50 s each, as hours:minutes:seconds
}

TEST(ColourMap, TurboRunsFromDarkBlueThroughGreenToDarkRed) {
  // (The polynomial approximation is least accurate at the very ends, so the hues are
  // checked just inside them.)
  const auto blue = turbo(0.05f), mid = turbo(0.5f), red = turbo(0.95f);
  EXPECT_GT(blue[2], blue[0]);
  EXPECT_GT(blue[2], blue[1]);
  EXPECT_GT(mid[1], mid[0]);  // green dominates the middle
  EXPECT_GT(mid[1], mid[2]);
  EXPECT_GT(red[0], red[1]);
  EXPECT_GT(red[0], red[2]);
  for (const auto& c : {turbo(0.0f), turbo(1.0f)}) EXPECT_LT(c[0] + c[1] + c[2], 1.0f);  // both ends dark
  EXPECT_EQ(turbo(-3.0f), turbo(0.0f));                                                  // clamped
  EXPECT_EQ(turbo(7.0f), turbo(1.0f));
}

namespace tof {
namespace {

TEST(Exr, TheHeaderCarriesTheCameraSoThatAFileStandsAlone) {
  test::TempDir dir;
  // A camera 1 m up looking along -z (the rig's forward) from x = 0.5 at the ground truth's time.
  const std::string scene = R"(format = 1
[sensor]
resolution = [16, 12]
fx = 20.0
fy = 21.0
cx = 7.0
cy = 5.5
distortion = [-0.1, 0.02, 0.001, -0.002, 0.003]
frame_rate_hz = 25.0
[sequence]
frames = 2
[camera]
position = [0.5, 1.0, 0.0]
look_at = [0.5, 1.0, -1.0]
[[object]]
shape = "plane"
position = [0.0, 0.0, -3.0]
)";
  Simulator sim(parse_scene_text(scene, dir.path() + "/s.toml"), 0);
  OutputDirectory out(sim.export_context(dir.path() + "/out", {"distance", "phase_0"}), {"exr"});
  out.prepare();
  out.write_frame(sim.render(1));
  Imf::InputFile file((dir.path() + "/out/exr/000001.exr").c_str());
  const Imf::Header& h = file.header();
  auto number = [&](const char* name) { return h.typedAttribute<Imf::DoubleAttribute>(name).value(); };
  EXPECT_EQ(h.typedAttribute<Imf::IntAttribute>("tofsim.frame").value(), 1);
  EXPECT_DOUBLE_EQ(number("tofsim.fx"), 20.0);
  EXPECT_DOUBLE_EQ(number("tofsim.fy"), 21.0);
  EXPECT_DOUBLE_EQ(number("tofsim.cx"), 7.0);
  EXPECT_DOUBLE_EQ(number("tofsim.cy"), 5.5);
  EXPECT_DOUBLE_EQ(number("tofsim.k1"), -0.1);
  EXPECT_DOUBLE_EQ(number("tofsim.p2"), -0.002);
  EXPECT_DOUBLE_EQ(number("tofsim.k3"), 0.003);
  EXPECT_DOUBLE_EQ(number("tofsim.frameStartTime_s"), 1 / 25.0);
  // The ground truth's time: the middle of the 4 x 1 ms acquisition.
  EXPECT_NEAR(number("tofsim.groundTruthTime_s"), 1 / 25.0 + 2e-3, 1e-12);
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("tofsim.unit.distance").value(), "m");
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("tofsim.unit.phase_0").value(), "electrons");
  ASSERT_TRUE(Imf::hasFramesPerSecond(h));
  EXPECT_EQ(Imf::framesPerSecond(h).n, 25);
  // The OpenCV camera's forward axis (z) is the rig's -z in the world, its y down.
  const Imath::M44d m = h.typedAttribute<Imf::M44dAttribute>("tofsim.cameraToWorld").value();
  EXPECT_NEAR(m[0][3], 0.5, 1e-12);
  EXPECT_NEAR(m[1][3], 1.0, 1e-12);
  EXPECT_NEAR(m[2][2], -1.0, 1e-12);  // z_cam -> -z_world
  EXPECT_NEAR(m[1][1], -1.0, 1e-12);  // y_cam (down) -> -y_world
  // OpenEXR's worldToCamera (row vectors, y up, z along the view): the world point 2 m ahead
  // of the camera is at (0, 0, 2) in it.
  ASSERT_TRUE(Imf::hasWorldToCamera(h));
  const Imath::V3f ahead = Imath::V3f(0.5f, 1.0f, -2.0f) * Imf::worldToCamera(h);
  EXPECT_NEAR(ahead.x, 0.0f, 1e-6f);
  EXPECT_NEAR(ahead.y, 0.0f, 1e-6f);
  EXPECT_NEAR(ahead.z, 2.0f, 1e-6f);
  const Imath::V3f above = Imath::V3f(0.5f, 2.0f, 0.0f) * Imf::worldToCamera(h);
  EXPECT_NEAR(above.y, 1.0f, 1e-6f);  // up is +y
}

}  // namespace
}  // namespace tof
