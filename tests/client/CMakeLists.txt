# weft::Client against a real weftd on loopback (WEFTD_PATH).
weft_test(client_test SOURCES client_test.cpp LIBS weft_client weft_spec weft_io LABELS e2e TIMEOUT 300)
target_compile_definitions(client_test PRIVATE WEFTD_PATH="$<TARGET_FILE:weftd>")
add_dependencies(client_test weftd)
