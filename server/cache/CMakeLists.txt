# Result cache of weftd: SHA-256, canonical cache keys, content-addressed blobs, per-slot results.
add_library(weft_cache STATIC sha256.cpp canonical.cpp local_blob_store.cpp result_cache.cpp)
target_include_directories(weft_cache PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_cache PUBLIC weft_sqlite weft_base OpenSSL::Crypto PRIVATE spdlog::spdlog)
