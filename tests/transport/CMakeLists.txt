weft_test(transport_sampling_test SOURCES exponential_test.cpp direction_test.cpp
          LIBS weft_transport)
weft_test(transport_geometry_test SOURCES cylinder_test.cpp LIBS weft_transport)
weft_test(transport_tracer_test SOURCES tracer_test.cpp LIBS weft_transport)
weft_test(transport_validation_test SOURCES validation_test.cpp LIBS weft_transport LABELS slow)
# End-to-end `weft slab` check (only where the CLI is part of the build).
if(TARGET weft)
  add_test(NAME transport_cli_slab COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_slab_test.sh
           $<TARGET_FILE:weft>)
  set_tests_properties(transport_cli_slab PROPERTIES LABELS unit TIMEOUT 120)
endif()
# The 4-lane walk (walk_x4.h) against Walk, and its AVX2 and portable builds against each other.
weft_test(transport_walk_x4_test SOURCES walk_x4_test.cpp LIBS weft_transport)
set_source_files_properties(walk_x4_test.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
