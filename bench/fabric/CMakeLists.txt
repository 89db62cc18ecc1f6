weft_bench(fabric_bench SOURCES fabric_bench.cpp LIBS weft_fabric)
