# weft_service: JobManager (queue, store, cache, workers) and the gRPC service on top of it.
add_library(weft_service STATIC job_manager.cpp job_dependencies.cpp weft_service.cpp grpc_status.cpp)
target_include_directories(weft_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_service PUBLIC weft_runner weft_store weft_cache weft_pool weft_proto gRPC::grpc++
                      PRIVATE spdlog::spdlog)
# The Estimate RPC (docs/accuracy.md): pilot and cost model from core/accuracy.
target_sources(weft_service PRIVATE estimate.cpp)
target_link_libraries(weft_service PUBLIC weft_accuracy weft_spec)
