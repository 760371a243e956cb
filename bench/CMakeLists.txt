add_executable(load_bench load_bench.cpp)
target_link_libraries(load_bench PRIVATE tof benchmark::benchmark assimp::assimp Coin::Coin)
set_target_properties(load_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
