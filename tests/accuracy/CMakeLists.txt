# core/accuracy: the cost model (fits on synthetic data with known constants, predictions, ETA)
# and the pilot run of a small thread job.
weft_test(accuracy_test SOURCES cost_model_test.cpp pilot_test.cpp LIBS weft_accuracy weft_thread)
# The Estimate RPC's behaviour (server/service/estimate.h), no network.
if(TARGET weft_service)
  weft_test(accuracy_estimate_service_test SOURCES estimate_service_test.cpp LIBS weft_service weft_accuracy)
endif()
# `weft estimate` as a child process (no server): JSON for the example, exit 2 for bad input.
if(TARGET weft)
  weft_test(accuracy_estimate_cli_test SOURCES estimate_cli_test.cpp)
  target_compile_definitions(accuracy_estimate_cli_test PRIVATE WEFT_PATH="$<TARGET_FILE:weft>"
                             WEFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(accuracy_estimate_cli_test weft)
endif()
