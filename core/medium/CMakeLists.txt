weft_library(medium SOURCES phase.cpp tabulated_phase.cpp DEPS weft_base)
