# weft_client: the C++ client of weftd (client/lib/client.h, docs/client.md).
add_library(weft_client STATIC client.cpp)
target_include_directories(weft_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_client PUBLIC weft_proto weft_brdf weft_io gRPC::grpc++ OpenSSL::Crypto)
