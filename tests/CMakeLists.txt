add_executable(tof_tests
  scene_desc_test.cpp
  shapes_test.cpp
  vrml_loader_test.cpp
  assimp_loader_test.cpp
  render_test.cpp
  lens_test.cpp
  anim_test.cpp
  vrml_animation_test.cpp
  sensor_test.cpp
  gather_test.cpp
  io_test.cpp
  export_test.cpp
  scene_edits_test.cpp
  import_isolation_test.cpp
  simulation_worker_test.cpp
  multipath_test.cpp
  indirect_filter_test.cpp
  material_test.cpp
  texture_test.cpp
  texture_checks_test.cpp
  from_model_test.cpp
  static_frame_test.cpp
  image_stats_test.cpp
  calibrate_test.cpp
  channels_test.cpp
  plugin_types_test.cpp
  path_tracer_backend_test.cpp
  flow_test.cpp
  preset_file_test.cpp
  kinect_v2_decoding_test.cpp
  test_util.cpp
)
target_link_libraries(tof_tests PRIVATE tof tof_viewer GTest::gtest_main assimp::assimp ZLIB::ZLIB OpenEXR::OpenEXR PkgConfig::STB)
# Plugins the loader must refuse: one built for another plugin interface, one that names none,
# one that takes a built-in stage's name.
foreach(plugin wrong_abi no_abi taken_name)
  add_library(tofsim_test_${plugin} MODULE plugins/${plugin}_stage.cpp)
  target_link_libraries(tofsim_test_${plugin} PRIVATE tofsim::plugin)
endforeach()
target_compile_definitions(tof_tests PRIVATE TOF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TOF_EXAMPLE_PLUGIN="$<TARGET_FILE:tofsim_example_stage>"
                                             TOF_WRONG_ABI_PLUGIN="$<TARGET_FILE:tofsim_test_wrong_abi>"
                                             TOF_NO_ABI_PLUGIN="$<TARGET_FILE:tofsim_test_no_abi>"
                                             TOF_TAKEN_NAME_PLUGIN="$<TARGET_FILE:tofsim_test_taken_name>")
set_target_properties(tof_tests PROPERTIES ENABLE_EXPORTS ON)
add_dependencies(tof_tests tofsim_example_stage tofsim_test_wrong_abi tofsim_test_no_abi tofsim_test_taken_name)
include(GoogleTest)
gtest_discover_tests(tof_tests DISCOVERY_TIMEOUT 60)

# The command line end to end, its files checked by an independent reader (numpy).
find_package(Python COMPONENTS Interpreter REQUIRED)
add_test(NAME cli_end_to_end
  COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py $<TARGET_FILE:tofsim> ${PROJECT_SOURCE_DIR})

# The layers of docs/architecture.md: no folder includes one above it.
# The multipath scene suite, small: the middle 0.3 of each scene with the full size's pixels,
# against the same targets (bench/multipath_suite.py, docs/physics.md); every scene renders, and
# the pairs that meet the targets keep meeting them. The known misses are the suite's open cases.
add_test(NAME multipath_suite_small
  COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/multipath_suite' && exec '${Python_EXECUTABLE}' '${PROJECT_SOURCE_DIR}/bench/multipath_suite.py' '$<TARGET_FILE:tofsim>' '${CMAKE_CURRENT_BINARY_DIR}/multipath_suite' --crop 0.3 --check --known-misses corridor:1,furnished_room:1,corridor:2,furnished_room:2,glossy_mirror:2,textured_walls:2,multipath_room:2")
add_test(NAME layers COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layers_test.py ${PROJECT_SOURCE_DIR})

# The installed CMake package builds examples/plugin out of tree, and the installed tofsim runs it.
add_test(NAME install_and_out_of_tree_plugin
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})

# docs/stages.md and docs/presets.md are generated from the stages' and presets' own
# declarations; they must not drift.
add_test(NAME stages_doc_in_sync
  COMMAND ${CMAKE_COMMAND} -DTOFSIM=$<TARGET_FILE:tofsim> -DSUBCOMMAND=stages -DDOC=${PROJECT_SOURCE_DIR}/docs/stages.md
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_generated_doc.cmake)
add_test(NAME scene_keys_doc_in_sync
  COMMAND ${CMAKE_COMMAND} -DTOFSIM=$<TARGET_FILE:tofsim> "-DGENERATORS=keys sensor;keys sampling;keys sequence;keys camera;keys light;keys object;keys transient;keys exposure;materials"
          -DDOC=${PROJECT_SOURCE_DIR}/docs/scene-format.md -P ${CMAKE_CURRENT_SOURCE_DIR}/check_generated_block.cmake)
add_test(NAME channels_doc_in_sync
  COMMAND ${CMAKE_COMMAND} -DTOFSIM=$<TARGET_FILE:tofsim> -DGENERATORS=channels
          -DDOC=${PROJECT_SOURCE_DIR}/docs/output.md -P ${CMAKE_CURRENT_SOURCE_DIR}/check_generated_block.cmake)
add_test(NAME presets_doc_in_sync
  COMMAND ${CMAKE_COMMAND} -DTOFSIM=$<TARGET_FILE:tofsim> -DSUBCOMMAND=presets -DDOC=${PROJECT_SOURCE_DIR}/docs/presets.md
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_generated_doc.cmake)

# The viewer under Xvfb with Mesa's software OpenGL: screenshots checked by an independent PNG reader.
find_program(XVFB_RUN xvfb-run REQUIRED)
add_test(NAME viewer_screenshots
  COMMAND ${XVFB_RUN} -a -s "-screen 0 1600x1000x24"
          ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.py $<TARGET_FILE:tofsim> ${PROJECT_SOURCE_DIR})

# Dataset integrity and hostile input, end to end (issue: datasets that cannot be corrupted).
add_test(NAME integrity_end_to_end
  COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integrity_test.py $<TARGET_FILE:tofsim> ${PROJECT_SOURCE_DIR})

# Untrusted scenes: hostile maps, names, code, numbers and model files are located errors.
add_test(NAME untrusted_end_to_end
  COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/untrusted_test.py $<TARGET_FILE:tofsim> ${PROJECT_SOURCE_DIR})

# Every camera preset reproduces its published figures (tofsim presets --conformance renders
# each condition; exit status 1 when a figure is out of tolerance).
add_test(NAME preset_conformance COMMAND $<TARGET_FILE:tofsim> presets --conformance)

# The Blender add-on, headless in Debian's Blender (scripts/install-deps.sh installs it): its
# dataset against Blender's own ray casts, camera matrices and object motion.
find_program(BLENDER blender REQUIRED)
add_test(NAME blender_addon
  COMMAND ${BLENDER} --background --factory-startup --python-exit-code 1
          --python ${PROJECT_SOURCE_DIR}/blender/tests/test_addon.py -- ${CMAKE_CURRENT_BINARY_DIR}/blender_addon_out)
set_tests_properties(blender_addon PROPERTIES ENVIRONMENT "TOFSIM=$<TARGET_FILE:tofsim>")
