weft_library(fabric
  SOURCES thread_sampler.cpp fabric_bsdf.cpp thread_cache.cpp
  DEPS weft_base weft_brdf weft_scene weft_thread)
# Fabric jobs (owner: server): one code path for `weft run` and weftd (fabric_job.h).
target_sources(weft_fabric PRIVATE fabric_job.cpp fabric_outputs.cpp)
target_link_libraries(weft_fabric PUBLIC weft_io weft_optics weft_weave)
