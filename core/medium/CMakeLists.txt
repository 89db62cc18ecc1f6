weft_library(medium SOURCES phase.cpp tabulated_phase.cpp medium.cpp mie_phase.cpp DEPS weft_base weft_mie weft_spectral Threads::Threads)
