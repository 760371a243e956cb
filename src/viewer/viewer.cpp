#include "tof/viewer/viewer.h"

#define GLFW_INCLUDE_NONE
#include <GL/gl.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <memory>
#include <thread>

#include <fmt/format.h>

#include "editor_panel.h"
#include "image_panel.h"
#include "scene_view.h"
#include "tof/core/error.h"
#include "tof/io/atomic_file.h"
#include "tof/io/png.h"
#include "tof/viewer/scene_edits.h"
#include "tof/viewer/simulation_worker.h"
#include "tof/core/channel_id.h"

namespace tof {
namespace {

// The window's pixels (the back buffer just drawn), top row first.
std::vector<uint8_t> read_framebuffer(int width, int height) {
  std::vector<uint8_t> bottom_up(size_t(width) * height * 3), top_down(bottom_up.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, bottom_up.data());
  const size_t row = size_t(width) * 3;
  for (int y = 0; y < height; ++y)
    std::copy_n(&bottom_up[size_t(height - 1 - y) * row], row, &top_down[size_t(y) * row]);
  return top_down;
}

// Everything the window shows and edits.
class ViewerState {
 public:
  explicit ViewerState(const ViewerOptions& o) : options_(o), edits_(o.scene, o.overrides) {
    good_overrides_ = edits_.overrides();
    frame_ = o.frame;
    std::vector<std::string> images = default_panes();
    for (size_t i = 0; i < std::min<size_t>(4, o.panes.size()); ++i) images[i] = o.panes[i];
    if (!o.panes.empty()) layout_ = o.panes.size() == 1 ? 0 : o.panes.size() == 2 ? 1 : 2;
    for (const std::string& image : images) {
      panels_.push_back(std::make_unique<ImagePanel>(image));
      for (const PaneRange& r : o.ranges)
        if (r.image == image) panels_.back()->set_range({r.low, r.high});
    }
    // A screenshot shows the first pass of a multipath frame: the same picture every time.
    if (!o.screenshot.empty()) worker_.set_max_passes(1);
    if (o.simulator) worker_.adopt(o.simulator, {o.scene, edits_.overrides(), o.seed, 0});
    request();
  }

  void request() { waiting_for_ = worker_.request({options_.scene, edits_.overrides(), options_.seed, frame_}); }

  // Takes a finished simulation; returns true when the one last asked for has arrived.
  bool poll() {
    auto result = worker_.poll();
    if (!result) return false;
    if (result->error.empty()) {
      frame_image_ = result->image;
      simulator_ = result->simulator;
      good_overrides_ = result->overrides;
      shown_frame_ = result->frame;
      paths_per_sample_ = result->paths_per_sample;
      ++version_;
      error_.clear();
    } else {
      // Keep the last good state: its simulator and image, and undo the edits.
      error_ = result->error;
      if (result->simulator) simulator_ = result->simulator;
      edits_.restore(good_overrides_);
      ++version_;  // the editor shows the good values again
    }
    return result->request_id == waiting_for_;
  }

  void apply_edit(const Override& o) {
    edits_.set(o.key, o.value);
    request();
  }

  bool busy() const { return worker_.busy(); }
  bool has_image() const { return frame_image_ != nullptr; }
  const std::string& error() const { return error_; }

  void draw(float width, float height) {
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(width, height));
    ImGui::Begin("tofsim", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoBringToFrontOnFocus);
    const float editor_w = 380;
    ImGui::BeginChild("editor", ImVec2(editor_w, 0), true);
    ImGui::Text("tofsim view: %s", options_.scene.c_str());
    if (simulator_ && editor_.draw(*simulator_, version_, time_s(), edits_)) request();
    ImGui::EndChild();
    ImGui::SameLine();
    ImGui::BeginChild("main", ImVec2(0, 0), false);
    timeline();
    if (!error_.empty()) {
      ImGui::PushStyleColor(ImGuiCol_ChildBg, ImVec4(0.55f, 0.05f, 0.05f, 1.0f));
      ImGui::BeginChild("error", ImVec2(0, 3.2f * ImGui::GetTextLineHeightWithSpacing()), true);
      ImGui::TextWrapped("edit refused, last good state kept:\n%s", error_.c_str());
      ImGui::EndChild();
      ImGui::PopStyleColor();
    }
    ImGui::SetNextItemWidth(160);
    ImGui::Combo("layout", &layout_, "one image\0two side by side\0four (2 x 2)\0");
    const int count = layout_ == 0 ? 1 : layout_ == 1 ? 2 : 4;
    const int columns = count == 1 ? 1 : 2;
    // Images on the left, the 3D view in the rest of the width.
    const float avail = ImGui::GetContentRegionAvail().x;
    const float image_w = std::min((avail * 0.62f) / float(columns) - 12, count == 1 ? 640.0f : 420.0f);
    const Frame* frame = frame_image_.get();
    ImGui::BeginGroup();
    SharedRange shared;  // set by the first pane that shares its range, in this UI frame
    for (int i = 0; i < count; ++i) {
      if (i % columns != 0) ImGui::SameLine();
      ImGui::BeginGroup();
      panels_[size_t(i)]->draw(frame, version_, i, image_w, shared);
      ImGui::EndGroup();
    }
    ImGui::EndGroup();
    ImGui::SameLine();
    const ImVec2 rest = ImGui::GetContentRegionAvail();
    if (simulator_ && rest.x > 80 && rest.y > 80) scene_view_.draw(*simulator_, time_s(), rest.x, rest.y);
    ImGui::EndChild();
    ImGui::End();
  }

 private:
  double time_s() const {
    if (!simulator_) return 0;
    return simulator_->timing(std::clamp(shown_frame_, 0, simulator_->frame_count() - 1)).gt_time_s;
  }

  void timeline() {
    const int frames = simulator_ ? simulator_->frame_count() : 1;
    if (ImGui::Button(playing_ ? "pause" : "play")) playing_ = !playing_;
    ImGui::SameLine();
    const bool back = ImGui::Button("<");
    ImGui::SameLine();
    const bool forward = ImGui::Button(">");
    ImGui::SameLine();
    int f = frame_;
    // Room for the time (and the multipath paths count) after the slider.
    const float after = paths_per_sample_ > 0 ? 560.0f : 260.0f;
    ImGui::SetNextItemWidth(std::max(120.0f, ImGui::GetContentRegionAvail().x - after));
    const bool scrubbed = ImGui::SliderInt("frame", &f, 0, std::max(0, frames - 1));
    ImGui::SameLine();
    ImGui::Text("t = %.4f s%s", time_s(), busy() ? "  simulating..." : "");
    if (paths_per_sample_ > 0) {
      // Multipath frames refine while they are looked at; an edit or another frame restarts.
      ImGui::SameLine();
      ImGui::Text("  paths per sample: %d%s", paths_per_sample_, worker_.refining() ? " (refining)" : "");
    }
    if (back) f = std::max(0, f - 1);
    if (forward) f = std::min(frames - 1, f + 1);
    // Playing steps on once the frame asked for is shown (as fast as it simulates).
    if (playing_ && !busy() && shown_frame_ == frame_) f = (frame_ + 1) % std::max(1, frames);
    if (f != frame_ || scrubbed) {
      frame_ = f;
      request();
    }
  }

  ViewerOptions options_;
  int paths_per_sample_ = 0;  // of the image shown; 0 without multipath
  SceneEdits edits_;
  std::vector<Override> good_overrides_;
  SimulationWorker worker_;
  uint64_t waiting_for_ = 0, version_ = 1;
  std::shared_ptr<const Frame> frame_image_;
  std::shared_ptr<const Simulator> simulator_;
  std::string error_;
  int frame_ = 0, shown_frame_ = 0, layout_ = 2;
  bool playing_ = false;
  std::vector<std::unique_ptr<ImagePanel>> panels_;
  EditorPanel editor_;
  SceneView scene_view_;
};

}  // namespace

const std::vector<std::string>& default_panes() {
  static const std::vector<std::string> images = {channel::distance.name, channel::amplitude.name, "distance_error",
                                                  channel::gt_distance.name};
  return images;
}

PaneRange parse_pane_range(const std::string& text) {
  const auto eq = text.find('=');
  const auto colon = text.find(':', eq == std::string::npos ? 0 : eq);
  PaneRange r;
  bool ok = eq != std::string::npos && eq > 0 && colon != std::string::npos;
  if (ok) {
    r.image = text.substr(0, eq);
    char* end = nullptr;
    const std::string low = text.substr(eq + 1, colon - eq - 1), high = text.substr(colon + 1);
    r.low = std::strtof(low.c_str(), &end);
    ok = !low.empty() && *end == 0;
    r.high = std::strtof(high.c_str(), &end);
    ok = ok && !high.empty() && *end == 0 && std::isfinite(r.low) && std::isfinite(r.high) && r.high > r.low;
  }
  if (!ok)
    throw InputError(
        fmt::format("--range {}: expected IMAGE=LOW:HIGH with LOW < HIGH, e.g. distance_error=-0.05:0.05", text));
  return r;
}

int run_viewer(const ViewerOptions& options) {
  glfwSetErrorCallback(
      [](int code, const char* text) { std::fprintf(stderr, "tofsim view: GLFW %d: %s\n", code, text); });
  if (!glfwInit()) {
    std::fprintf(stderr, "error: cannot open a window (no display? under a headless machine use xvfb-run)\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  if (!options.screenshot.empty()) glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(options.width, options.height, "tofsim view", nullptr, nullptr);
  if (!window) {
    std::fprintf(stderr, "error: cannot create an OpenGL 3.3 window\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(1);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to the user's files
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 330");

  int status = 0;
  {
    ViewerState state(options);
    // Screenshot mode: wait for frame K (and the --edit results), draw, save, leave.
    size_t edits_applied = 0;
    bool ready = false;
    int frames_after_ready = 0;
    const auto started = std::chrono::steady_clock::now();
    while (!glfwWindowShouldClose(window)) {
      glfwPollEvents();
      const bool arrived = state.poll();
      if (arrived && state.has_image() && edits_applied < options.edits.size()) {
        state.apply_edit(options.edits[edits_applied++]);  // as if typed, one after the other
      } else if (arrived && edits_applied == options.edits.size()) {
        ready = true;
      }
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      int w = 0, h = 0;
      glfwGetFramebufferSize(window, &w, &h);
      state.draw(float(w), float(h));
      ImGui::Render();
      glViewport(0, 0, w, h);
      glClearColor(0.1f, 0.1f, 0.12f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      if (!options.screenshot.empty()) {
        // Two more UI frames after the result: ImGui lays out new content on the frame after.
        if (ready && !state.busy() && ++frames_after_ready == 3) {
          try {
            write_file_atomically(options.screenshot, encode_png_rgb8(w, h, read_framebuffer(w, h)));
          } catch (const std::exception& e) {
            std::fprintf(stderr, "error: %s\n", e.what());
            status = 1;
          }
          break;
        }
        if (std::chrono::steady_clock::now() - started > std::chrono::minutes(5)) {
          std::fprintf(stderr, "error: frame %d was not simulated within 5 minutes\n", options.frame);
          status = 1;
          break;
        }
      }
      glfwSwapBuffers(window);
      if (!options.screenshot.empty() && !ready) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return status;
}

}  // namespace tof
