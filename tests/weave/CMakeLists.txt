weft_test(weave_test SOURCES weave_test.cpp spline_test.cpp fabric_test.cpp tube_test.cpp mesh_io_test.cpp
          LIBS weft_weave)
if(TARGET weft_spec)
  weft_test(fabric_convert_test SOURCES fabric_convert_test.cpp LIBS weft_spec)
endif()
