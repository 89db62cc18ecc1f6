# weftd's parts in-process: the thread JobRunner and its tallies, options, status mapping.
weft_test(service_runner_test SOURCES runner_test.cpp LIBS weft_runner weft_spec)
weft_test(service_options_test SOURCES options_test.cpp LIBS weft_service weft_weftd_options)
