weft_bench(thread_bench SOURCES thread_bench.cpp LIBS weft_thread weft_spec)
target_compile_definitions(thread_bench PRIVATE WEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
