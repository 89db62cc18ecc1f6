weft_library(optics SOURCES sampling.cpp microfacet.cpp bsdf_sample.cpp cook_torrance.cpp
             DEPS weft_base)
