# Worker pool of weftd: a priority queue, per-job cancel flags, graceful stop.
add_library(weft_pool STATIC task_pool.cpp)
target_include_directories(weft_pool PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_pool PUBLIC weft_base Threads::Threads PRIVATE spdlog::spdlog)
