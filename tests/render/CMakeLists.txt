weft_test(render_brdf_test SOURCES render_brdf_test.cpp LIBS weft_render weft_io)
