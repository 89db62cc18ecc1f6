weft_bench(medium_bench SOURCES medium_bench.cpp LIBS weft_medium)
