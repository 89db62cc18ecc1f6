weft_test(scene_test SOURCES tile_scene_test.cpp LIBS weft_scene)
weft_test(scene_statistical_test SOURCES open_area_test.cpp LIBS weft_scene)
