weft_library(base SOURCES status.cpp vec3.cpp DEPS Threads::Threads)
