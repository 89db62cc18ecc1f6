weft_library(weave SOURCES weave.cpp spline.cpp fabric.cpp tube.cpp mesh_io.cpp DEPS weft_base)
