# weft_render_example: a renderer's use of Weft (weft::Client + core/render + Embree). Added from
# client/CMakeLists.txt.
add_executable(weft_render_example main.cpp)
target_link_libraries(weft_render_example PRIVATE weft_client weft_render weft_scene weft_io weft_spec embree)
