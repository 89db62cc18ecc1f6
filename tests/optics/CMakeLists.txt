weft_test(optics_fresnel_test SOURCES fresnel_test.cpp LIBS weft_optics)
weft_test(optics_sampling_test SOURCES sampling_test.cpp LIBS weft_optics)
weft_test(optics_chi2_test SOURCES optics_chi2_test.cpp chi2_sphere.cpp LIBS weft_optics
          LABELS slow)
weft_test(optics_microfacet_test SOURCES microfacet_test.cpp LIBS weft_optics)
weft_test(optics_cook_torrance_test SOURCES cook_torrance_test.cpp LIBS weft_optics)
weft_test(optics_albedo_table_test SOURCES albedo_table_test.cpp LIBS weft_optics)
