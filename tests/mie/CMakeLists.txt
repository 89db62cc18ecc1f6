weft_test(mie_test SOURCES mie_test.cpp LIBS weft_mie)
