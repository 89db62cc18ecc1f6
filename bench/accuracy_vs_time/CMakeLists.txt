# accuracy_vs_time: error against wall time for the thread and fabric examples (bench/README.md,
# "accuracy vs time"). A plain program (not Google Benchmark, not a ctest test).
add_executable(accuracy_vs_time accuracy_vs_time.cpp)
target_link_libraries(accuracy_vs_time PRIVATE weft_accuracy weft_thread weft_fabric weft_scene weft_io weft_spec)
target_compile_definitions(accuracy_vs_time PRIVATE WEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
