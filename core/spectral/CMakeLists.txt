weft_library(spectral SOURCES spectrum.cpp cie_data.cpp colour.cpp response.cpp DEPS weft_base)
