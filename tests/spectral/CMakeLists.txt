weft_test(spectral_test SOURCES spectrum_test.cpp cie_data_test.cpp colour_test.cpp LIBS weft_spectral)
