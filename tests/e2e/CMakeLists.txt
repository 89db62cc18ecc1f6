# End-to-end tests: a real weftd process on a loopback port (WEFTD_PATH), generated stubs.
# e2e_service_test: a few seconds (label e2e); e2e_durability_test restarts servers and waits for
# shutdowns, ~15 s (label slow; weft_test takes one label word per test here).
foreach(t service_test durability_test task_checkpoint_test)
  if(t STREQUAL "durability_test" OR t STREQUAL "task_checkpoint_test")
    set(label slow)
  else()
    set(label e2e)
  endif()
  weft_test(e2e_${t} SOURCES ${t}.cpp LIBS weft_runner weft_spec weft_io weft_proto gRPC::grpc++ LABELS ${label}
            TIMEOUT 300)
  target_compile_definitions(e2e_${t} PRIVATE WEFTD_PATH="$<TARGET_FILE:weftd>")
  add_dependencies(e2e_${t} weftd)
endforeach()
target_link_libraries(e2e_task_checkpoint_test PRIVATE weft_store)  # reads the stored task
# Fabric jobs through weftd (owner: server): e2e_fabric_test (label e2e; it also runs the weft CLI,
# WEFT_PATH, to compare with `weft run`), e2e_fabric_durability_test (kill -9 and resume; slow).
foreach(t fabric_test fabric_durability_test)
  if(t STREQUAL "fabric_durability_test")
    set(label slow)
  else()
    set(label e2e)
  endif()
  weft_test(e2e_${t} SOURCES ${t}.cpp LIBS weft_runner weft_spec weft_io weft_proto gRPC::grpc++ LABELS ${label}
            TIMEOUT 300)
  target_compile_definitions(e2e_${t} PRIVATE WEFTD_PATH="$<TARGET_FILE:weftd>" WEFT_PATH="$<TARGET_FILE:weft>")
  add_dependencies(e2e_${t} weftd weft)
endforeach()
