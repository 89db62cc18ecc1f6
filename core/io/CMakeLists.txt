weft_library(io SOURCES json_text.cpp exr_brdf.cpp bitmap_font.cpp png_image.cpp png_plot.cpp brdf_figures.cpp
             DEPS weft_brdf OpenEXR::OpenEXR PNG::PNG)
