weft_library(io SOURCES json_text.cpp exr_brdf.cpp DEPS weft_brdf OpenEXR::OpenEXR PNG::PNG)
