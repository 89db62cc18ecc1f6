add_library(weft_test_support STATIC stats.cpp)
target_include_directories(weft_test_support PUBLIC ${PROJECT_SOURCE_DIR})
