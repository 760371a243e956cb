add_executable(tofsim main.cpp)
target_link_libraries(tofsim PRIVATE tof tof_viewer CLI11::CLI11 TBB::tbb spdlog::spdlog)
# The binary lives at the top of the build tree so that the README's commands are short.
set_target_properties(tofsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Plugins resolve the stage registry's symbols from the program.
set_target_properties(tofsim PROPERTIES ENABLE_EXPORTS ON)
target_link_options(tofsim PRIVATE -Wl,--whole-archive $<TARGET_FILE:tof> -Wl,--no-whole-archive)
