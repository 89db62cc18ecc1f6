# weftd: the server binary (docs/server.md).
add_library(weft_weftd_options STATIC options.cpp)
target_include_directories(weft_weftd_options PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_weftd_options PUBLIC weft_base)
add_executable(weftd main.cpp)
target_link_libraries(weftd PRIVATE weft_service weft_weftd_options gRPC::grpc++_reflection spdlog::spdlog)
