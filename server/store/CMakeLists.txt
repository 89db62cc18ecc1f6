# Durable job state of weftd (plain C++: no gRPC/Protobuf, so other stores and tests need no network).
add_library(weft_sqlite STATIC sqlite_db.cpp)
target_include_directories(weft_sqlite PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_sqlite PUBLIC weft_base SQLite::SQLite3)

add_library(weft_store STATIC sqlite_job_store.cpp)
target_include_directories(weft_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_store PUBLIC weft_sqlite weft_base PRIVATE OpenSSL::Crypto spdlog::spdlog)
