weft_bench(effects_bench SOURCES effects_bench.cpp LIBS weft_thread weft_spec)
target_compile_definitions(effects_bench PRIVATE WEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
