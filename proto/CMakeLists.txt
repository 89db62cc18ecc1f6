# One proto library (weft_proto), linked by the server, the client library and the CLI.
# Every proto/weft/v1/*.proto is compiled; services also get gRPC stubs.
file(GLOB WEFT_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/weft/v1/*.proto)
list(SORT WEFT_PROTOS)
set(gen_dir ${PROJECT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_srcs "")
foreach(proto ${WEFT_PROTOS})
  get_filename_component(stem ${proto} NAME_WE)
  set(base ${gen_dir}/weft/v1/${stem})
  add_custom_command(
    OUTPUT ${base}.pb.cc ${base}.pb.h ${base}.grpc.pb.cc ${base}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${gen_dir}
      --grpc_out=${gen_dir}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${proto}
    DEPENDS ${proto} ${WEFT_PROTOS}
    COMMENT "protoc ${stem}.proto")
  list(APPEND gen_srcs ${base}.pb.cc ${base}.grpc.pb.cc)
endforeach()
add_library(weft_proto STATIC ${gen_srcs})
target_include_directories(weft_proto PUBLIC ${gen_dir})
target_link_libraries(weft_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to warn about.
target_compile_options(weft_proto PRIVATE -w)

# proto/convert: the one place where Protobuf messages become core/ types (library weft_spec).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/convert/CMakeLists.txt)
  add_subdirectory(convert)
endif()
