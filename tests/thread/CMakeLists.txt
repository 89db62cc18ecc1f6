weft_test(thread_unit_test SOURCES geometry_test.cpp energy_test.cpp effects_test.cpp wall_geometry_test.cpp
          spectral_phase_guide_test.cpp hero_selection_test.cpp
          LIBS weft_thread)
weft_test(thread_exit_bins_test SOURCES exit_bins_test.cpp beam_tally_test.cpp LIBS weft_thread)
weft_test(thread_statistical_test SOURCES estimators_test.cpp reciprocity_test.cpp beam_sampling_test.cpp
          LIBS weft_thread LABELS slow)
if(TARGET weft_transport)
  weft_test(thread_slab_limit_test SOURCES slab_limit_test.cpp LIBS weft_thread weft_transport LABELS slow)
  weft_test(thread_slab_validation_test SOURCES slab_validation_test.cpp LIBS weft_thread weft_transport
            LABELS slow)
endif()
weft_test(thread_band_math_test SOURCES band_math_test.cpp forced_roulette_test.cpp forced_lattice_test.cpp forced_batch_test.cpp
          LIBS weft_thread)
