# weft_spec: the one place where Protobuf messages (weft_proto) become core/ types, with the
# validation that names each field by its JSON path. Linked by the CLI and the server.
add_library(weft_spec STATIC json_errors.cpp spectral_convert.cpp medium_convert.cpp)
target_include_directories(weft_spec PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_spec PUBLIC weft_proto weft_medium weft_spectral weft_base)
# thread engine (owner: thread): JobSpec -> thread::ThreadJob
target_sources(weft_spec PRIVATE thread_convert.cpp)
target_link_libraries(weft_spec PUBLIC weft_thread)
# fabric geometry (owner: weave): FabricGeometry -> FabricGeometryParams, TubeOptions
target_sources(weft_spec PRIVATE fabric_convert.cpp)
target_link_libraries(weft_spec PUBLIC weft_weave)
# job files of either kind and fabric jobs (owner: server): FabricJobSpec -> fabric::FabricJob
target_sources(weft_spec PRIVATE job_convert.cpp)
target_link_libraries(weft_spec PUBLIC weft_fabric)
# Estimate responses (owner: accuracy): core/accuracy's prediction -> EstimateResponse
target_sources(weft_spec PRIVATE estimate_convert.cpp)
target_link_libraries(weft_spec PUBLIC weft_accuracy)
