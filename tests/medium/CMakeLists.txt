weft_test(medium_phase_test SOURCES phase_test.cpp LIBS weft_medium)
weft_test(medium_tabulated_phase_test SOURCES tabulated_phase_test.cpp LIBS weft_medium)
