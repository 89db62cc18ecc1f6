weft_test(fabric_test SOURCES fabric_test.cpp LIBS weft_fabric)
weft_test(fabric_statistical_test SOURCES fabric_statistical_test.cpp LIBS weft_fabric LABELS slow)
