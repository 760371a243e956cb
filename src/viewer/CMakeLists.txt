# The interactive viewer (tofsim view): Dear ImGui 1.86 from Debian's libimgui-dev (a static
# library with its GLFW and OpenGL 3 backends, pkg-config `imgui`, no CMake config), GLFW 3,
# OpenGL.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED)

add_library(tof_viewer STATIC
  scene_edits.cpp
  simulation_worker.cpp
  image_values.cpp
  image_stats.cpp
  image_panel.cpp
  scene_view.cpp
  editor_panel.cpp
  viewer.cpp
)
target_link_libraries(tof_viewer PUBLIC tof PRIVATE PkgConfig::IMGUI glfw OpenGL::GL)
