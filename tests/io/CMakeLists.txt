weft_test(io_exr_brdf_test SOURCES exr_brdf_test.cpp json_text_test.cpp LIBS weft_io)
weft_test(io_plot_test SOURCES png_plot_test.cpp png_image_test.cpp brdf_figures_test.cpp LIBS weft_io)
