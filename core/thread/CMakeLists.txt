weft_library(thread
  SOURCES thread_model.cpp spectral_phase.cpp band_math.cpp tracer.cpp forced_lattice.cpp forced_batch.cpp beam_tally.cpp beam_estimator.cpp vsf_estimator.cpp
          thread_job.cpp
  DEPS weft_transport weft_base weft_medium weft_optics weft_brdf)
