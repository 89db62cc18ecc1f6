weft_library(brdf SOURCES tabulated_brdf.cpp DEPS weft_base)
