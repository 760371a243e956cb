add_library(tof
  core/error.cpp
  core/text.cpp
  scene/scene_desc.cpp
  scene/toml_reader.cpp
  scene/mesh.cpp
  scene/shapes.cpp
  scene/gzip.cpp
  scene/vrml_loader.cpp
  scene/vrml_animation.cpp
  scene/assimp_loader.cpp
  scene/model_loader.cpp
  scene/pose.cpp
  scene/scene.cpp
  anim/track.cpp
  render/camera.cpp
  render/schedule.cpp
  render/embree_device.cpp
  render/embree_renderer.cpp
  render/gather.cpp
  render/ground_truth.cpp
  render/lens.cpp
  render/pixel_samples.cpp
  io/npy.cpp
  io/atomic_file.cpp
  io/channels.cpp
  io/meta.cpp
  io/output.cpp
  simulator.cpp
  sensor/registry.cpp
  sensor/pipeline.cpp
  sensor/stages/registration.cpp
  sensor/stages/radiometry.cpp
  sensor/stages/correlation.cpp
  sensor/stages/shot_noise.cpp
  sensor/stages/read_noise.cpp
  sensor/stages/saturation.cpp
  sensor/stages/demodulation.cpp
)
target_include_directories(tof PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(tof PUBLIC TOF_VERSION="${PROJECT_VERSION}")
target_link_libraries(tof
  PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE embree TBB::tbb Coin::Coin assimp::assimp tomlplusplus::tomlplusplus ZLIB::ZLIB spdlog::spdlog)
