# End-to-end tests: a real weftd process on a loopback port (WEFTD_PATH), generated stubs.
foreach(t service_test durability_test)
  if(t STREQUAL "durability_test")
    set(labels "e2e;slow")
  else()
    set(labels "e2e")
  endif()
  weft_test(e2e_${t} SOURCES ${t}.cpp LIBS weft_runner weft_spec weft_io weft_proto gRPC::grpc++ LABELS ${labels}
            TIMEOUT 300)
  target_compile_definitions(e2e_${t} PRIVATE WEFTD_PATH="$<TARGET_FILE:weftd>")
  add_dependencies(e2e_${t} weftd)
endforeach()
