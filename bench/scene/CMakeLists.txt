weft_bench(scene_bench SOURCES scene_bench.cpp LIBS weft_scene)
