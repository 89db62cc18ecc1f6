# The photon tracer (issue 3): free paths, Fresnel boundaries, events, geometries (slab,
# cylinder), the deterministic batch runner and the slab validation experiment.
weft_library(transport SOURCES direction.cpp exponential.cpp records.cpp slab_experiment.cpp
             DEPS weft_medium weft_base)
