# Issue 7, "simulate only what the scene calls for" (docs/effects.md): counters prove the engine
# runs only what a job asks for.
weft_test(effects_test SOURCES thread_effects_test.cpp response_test.cpp LIBS weft_thread weft_spectral)
if(TARGET weft_spec)
  weft_test(effects_convert_test SOURCES convert_test.cpp fabric_convert_test.cpp LIBS weft_spec weft_io)
  target_compile_definitions(effects_convert_test PRIVATE WEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TARGET weft_fabric)
  weft_test(effects_fabric_test SOURCES fabric_effects_test.cpp LIBS weft_fabric)
endif()
if(TARGET weft_runner)
  weft_test(effects_runner_key_test SOURCES runner_key_test.cpp LIBS weft_runner weft_spec)
endif()
