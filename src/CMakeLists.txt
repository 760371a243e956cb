add_library(tof
  calibrate.cpp
  preset_conformance.cpp
  core/error.cpp
  core/text.cpp
  core/stop.cpp
  core/file_bytes.cpp
  core/json_depth.cpp
  core/channel_name.cpp
  core/content_hash.cpp
  scene/scene_desc.cpp
  scene/read_poses.cpp
  scene/read_sensor.cpp
  scene/read_lights.cpp
  scene/read_objects.cpp
  scene/scene_keys.cpp
  scene/ambient_light.cpp
  scene/overrides.cpp
  scene/toml_depth.cpp
  scene/scene_save.cpp
  scene/sensor_presets.cpp
  scene/preset_file.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/builtin_presets.cpp
  import/texture_image.cpp
  import/png_palette.cpp
  import/bmp_pixels.cpp
  import/tga_pixels.cpp
  import/texture_format.cpp
  import/jpeg_end.cpp
  scene/toml_reader.cpp
  import/mesh.cpp
  import/shapes.cpp
  import/gzip.cpp
  import/vrml_loader.cpp
  import/coin_setup.cpp
  import/polygon_triangulation.cpp
  import/vrml_animation.cpp
  import/assimp_loader.cpp
  import/gltf_node_tree.cpp
  import/model_loader.cpp
  import/model_screen.cpp
  import/model_serialization.cpp
  import/isolated_import.cpp
  scene/pose.cpp
  import/scene.cpp
  anim/track.cpp
  scene/tracks.cpp
  render/camera.cpp
  render/camera_rays.cpp
  sensor/schedule.cpp
  render/embree_device.cpp
  render/embree_renderer.cpp
  render/embree_scene.cpp
  render/mirror_planes.cpp
  render/surfaces.cpp
  render/mesh_bvh.cpp
  render/gather.cpp
  render/ground_truth.cpp
  render/scene_flow.cpp
  render/indirect_filter.cpp
  render/lens.cpp
  scene/light_profile.cpp
  render/pixel_samples.cpp
  render/sample_buffer.cpp
  render/renderer_registry.cpp
  render/material.cpp
  render/materials/registration.cpp
  render/materials/diffuse.cpp
  render/materials/glossy.cpp
  render/materials/mirror.cpp
  core/npy.cpp
  io/atomic_file.cpp
  core/channels.cpp
  io/meta.cpp
  io/output.cpp
  io/folder_lock.cpp
  io/run_identity.cpp
  io/background_writer.cpp
  io/progress.cpp
  io/json_progress.cpp
  io/png.cpp
  io/colour_map.cpp
  io/formats/registration.cpp
  io/formats/npy_format.cpp
  io/formats/npz_format.cpp
  io/zip_archive.cpp
  io/formats/exr_format.cpp
  io/formats/png16_format.cpp
  io/formats/ply_format.cpp
  io/formats/preview_format.cpp
  simulator.cpp
  render_job.cpp
  sensor/registry.cpp
  sensor/python_stages.cpp
  sensor/pipeline.cpp
  sensor/pointwise_stage.cpp
  sensor/plugin.cpp
  sensor/scene_code.cpp
  sensor/stages/registration.cpp
  sensor/stages/radiometry.cpp
  sensor/stages/correlation.cpp
  sensor/stages/shot_noise.cpp
  sensor/stages/read_noise.cpp
  sensor/stages/saturation.cpp
  sensor/stages/demodulation.cpp
  sensor/stages/fixed_pattern.cpp
  sensor/stages/adc.cpp
  sensor/stages/distance_noise.cpp
  sensor/stages/subframe_average.cpp
  sensor/stages/expression.cpp
  sensor/stages/transient.cpp
  sensor/stages/pixel_delay.cpp
  sensor/stages/lens_scatter.cpp
  sensor/stages/crosstalk.cpp
  sensor/stages/kinect_v2_decoding.cpp
  sensor/stages/indirect_filter.cpp
)
target_include_directories(tof PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The camera presets are files (presets/NAME.toml), compiled in.
file(GLOB preset_files RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/presets/*.toml)
list(SORT preset_files)
list(TRANSFORM preset_files PREPEND ${PROJECT_SOURCE_DIR}/ OUTPUT_VARIABLE preset_paths)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/builtin_presets.cpp
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} "-DPRESETS=${preset_files}"
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/builtin_presets.cpp -P ${PROJECT_SOURCE_DIR}/cmake/embed_presets.cmake
  DEPENDS ${preset_paths} ${PROJECT_SOURCE_DIR}/cmake/embed_presets.cmake
  COMMENT "Embedding the camera presets"
  VERBATIM)
target_compile_definitions(tof PUBLIC TOF_VERSION="${PROJECT_VERSION}")
target_link_libraries(tof
  PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json TBB::tbb TBB::tbbmalloc ${CMAKE_DL_LIBS}
  PRIVATE embree TBB::tbb OpenEXR::OpenEXR PNG::PNG Coin::Coin muparser::muparser assimp::assimp tomlplusplus::tomlplusplus ZLIB::ZLIB spdlog::spdlog PkgConfig::STB)
