weft_test(optics_fresnel_test SOURCES fresnel_test.cpp LIBS weft_optics)
weft_test(optics_sampling_test SOURCES sampling_test.cpp LIBS weft_optics)
