weft_library(scene SOURCES embree_handles.cpp tile_scene.cpp DEPS weft_weave embree)
