# weft_runner: the physics-facing part of weftd (JobRunner: plan tasks, run one, merge, finalise).
add_library(weft_runner STATIC thread_tally.cpp thread_runner.cpp thread_slices.cpp slice_cache.cpp beam_checkpoint.cpp
            thread_planned_job.cpp)
target_include_directories(weft_runner PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_runner PUBLIC weft_spec weft_thread weft_io weft_cache weft_proto weft_base
                      PRIVATE spdlog::spdlog)
# fabric jobs (owner: server): fabric_runner.h
target_sources(weft_runner PRIVATE fabric_runner.cpp)
target_link_libraries(weft_runner PUBLIC weft_fabric)
