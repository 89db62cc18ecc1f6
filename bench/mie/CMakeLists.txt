weft_bench(mie_bench SOURCES mie_bench.cpp LIBS weft_mie)
