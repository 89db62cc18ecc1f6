weft_library(optics SOURCES sampling.cpp microfacet.cpp bsdf_sample.cpp cook_torrance.cpp
             albedo_table.cpp DEPS weft_base)
