# The example stage plugin. Out of tree, a plugin needs the tof headers with Eigen and TBB; the stage
# registry's symbols come from the host program (tofsim exports them).
add_library(tofsim_example_stage MODULE offset_stage.cpp)
target_include_directories(tofsim_example_stage PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(tofsim_example_stage PRIVATE Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json TBB::tbb)
set_target_properties(tofsim_example_stage PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
