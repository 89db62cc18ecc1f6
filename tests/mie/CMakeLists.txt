weft_test(mie_test SOURCES mie_test.cpp LIBS weft_mie)
weft_test(mie_lognormal_test SOURCES lognormal_test.cpp LIBS weft_mie)
weft_test(mie_lognormal_convergence_test SOURCES lognormal_convergence_test.cpp LIBS weft_mie LABELS slow)
