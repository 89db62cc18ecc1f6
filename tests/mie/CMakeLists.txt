weft_test(mie_test SOURCES mie_test.cpp LIBS weft_mie)
weft_test(mie_lognormal_test SOURCES lognormal_test.cpp LIBS weft_mie)
weft_test(mie_lognormal_convergence_test SOURCES lognormal_convergence_test.cpp LIBS weft_mie LABELS slow)
# End-to-end: runs the built `weft mie` (only where the CLI target exists).
if(TARGET weft)
  weft_test(mie_cli_test SOURCES cli_test.cpp LIBS weft_mie)
  target_compile_definitions(mie_cli_test PRIVATE WEFT_BINARY="$<TARGET_FILE:weft>")
  add_dependencies(mie_cli_test weft)
endif()
