weft_test(medium_phase_test SOURCES phase_test.cpp LIBS weft_medium)
weft_test(medium_tabulated_phase_test SOURCES tabulated_phase_test.cpp LIBS weft_medium)
weft_test(medium_test SOURCES medium_test.cpp LIBS weft_medium)
# proto/convert and the CLI (built only where the proto library and the weft binary exist).
if(TARGET weft_spec)
  weft_test(medium_convert_test SOURCES convert_test.cpp LIBS weft_spec)
  target_compile_definitions(medium_convert_test PRIVATE WEFT_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/media")
endif()
if(TARGET weft)
  weft_test(medium_cli_test SOURCES cli_test.cpp)
  target_compile_definitions(medium_cli_test PRIVATE WEFT_BIN="$<TARGET_FILE:weft>"
                             WEFT_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/media")
  add_dependencies(medium_cli_test weft)
endif()
