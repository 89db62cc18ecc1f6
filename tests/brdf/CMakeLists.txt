weft_test(brdf_test SOURCES tabulated_brdf_test.cpp LIBS weft_brdf)
