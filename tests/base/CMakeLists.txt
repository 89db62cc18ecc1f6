weft_test(base_test SOURCES base_test.cpp LIBS weft_base)
weft_test(core_purity_test SOURCES core_purity_test.cpp)
target_compile_definitions(core_purity_test PRIVATE WEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
