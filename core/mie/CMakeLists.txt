weft_library(mie SOURCES mie.cpp lognormal.cpp DEPS weft_base)
