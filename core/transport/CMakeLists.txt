# The photon tracer (issue 3): free paths, Fresnel boundaries, events, geometries (slab,
# cylinder), the deterministic batch runner and the slab validation experiment.
weft_library(transport SOURCES direction.cpp exponential.cpp records.cpp slab_experiment.cpp
             DEPS weft_medium weft_base)
# The 4-lane slab walk (walk_x4.h) is instantiated there: without errno its square roots are one
# vector instruction (the same values).
set_source_files_properties(slab_experiment.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
