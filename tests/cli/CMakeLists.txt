# The weft CLI's remote commands run as child processes against a real weftd (WEFT_PATH, WEFTD_PATH).
weft_test(cli_test SOURCES cli_test.cpp LIBS weft_client weft_spec weft_io LABELS e2e TIMEOUT 300)
target_compile_definitions(cli_test PRIVATE WEFTD_PATH="$<TARGET_FILE:weftd>" WEFT_PATH="$<TARGET_FILE:weft>")
add_dependencies(cli_test weftd weft)
# The progress printer on its own (no server).
weft_test(cli_progress_test SOURCES progress_test.cpp LIBS weft_cli_lib)
