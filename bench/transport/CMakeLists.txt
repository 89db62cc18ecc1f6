weft_bench(transport_bench SOURCES transport_bench.cpp LIBS weft_transport weft_medium weft_base)
