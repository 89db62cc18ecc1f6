weft_bench(optics_bench SOURCES optics_bench.cpp LIBS weft_optics)
