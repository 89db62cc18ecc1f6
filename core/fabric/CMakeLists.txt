weft_library(fabric
  SOURCES thread_sampler.cpp fabric_bsdf.cpp thread_cache.cpp
  DEPS weft_base weft_brdf weft_scene weft_thread)
