weft_library(medium SOURCES phase.cpp DEPS weft_base)
