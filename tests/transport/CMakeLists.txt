weft_test(transport_sampling_test SOURCES exponential_test.cpp direction_test.cpp
          LIBS weft_transport)
weft_test(transport_geometry_test SOURCES cylinder_test.cpp LIBS weft_transport)
weft_test(transport_tracer_test SOURCES tracer_test.cpp LIBS weft_transport)
weft_test(transport_validation_test SOURCES validation_test.cpp LIBS weft_transport LABELS slow)
