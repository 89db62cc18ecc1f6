weft_library(io SOURCES json_text.cpp exr_brdf.cpp bitmap_font.cpp png_image.cpp png_plot.cpp brdf_figures.cpp thread_summary.cpp
             DEPS weft_brdf weft_thread OpenEXR::OpenEXR PNG::PNG)
