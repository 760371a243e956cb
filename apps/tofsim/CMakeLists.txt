add_executable(tofsim main.cpp embedded_python.cpp)
# pybind11::embed links libpython: Python stages run in an interpreter started on first use.
target_link_libraries(tofsim PRIVATE tof tof_viewer tof_python_stage pybind11::embed CLI11::CLI11 TBB::tbb
                                     spdlog::spdlog)
# The binary lives at the top of the build tree so that the README's commands are short.
set_target_properties(tofsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Plugins resolve the stage registry's symbols from the program.
set_target_properties(tofsim PROPERTIES ENABLE_EXPORTS ON)
target_link_options(tofsim PRIVATE -Wl,--whole-archive $<TARGET_FILE:tof> -Wl,--no-whole-archive)
