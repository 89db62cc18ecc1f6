# weft_client (client/lib): the C++ client of weftd, used by the remote commands.
add_subdirectory(lib)

# The weft CLI. Each cli/cmd_*.cpp registers one subcommand (WEFT_CLI_COMMAND); adding a file is
# all it takes to add a command. The client library (issue "The client library") joins here.
file(GLOB WEFT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(FILTER WEFT_CLI_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(weft_cli_lib STATIC ${WEFT_CLI_SOURCES})
target_include_directories(weft_cli_lib PUBLIC ${PROJECT_SOURCE_DIR})
file(GLOB WEFT_CORE_DIRS LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/core/*)
set(core_libs "")
foreach(dir ${WEFT_CORE_DIRS})
  if(EXISTS ${dir}/CMakeLists.txt)
    get_filename_component(mod ${dir} NAME)
    list(APPEND core_libs weft_${mod})
  endif()
endforeach()
# weft_spec (proto/convert): Protobuf messages <-> core types, shared by the CLI and the server.
if(TARGET weft_spec)
  list(APPEND core_libs weft_spec)
endif()
target_link_libraries(weft_cli_lib PUBLIC ${core_libs} weft_proto weft_client)
# `weft run` of a fabric job runs its thread jobs with weftd's runner (one code path, equal bytes).
target_link_libraries(weft_cli_lib PUBLIC weft_runner)
add_executable(weft cli/main.cpp)
# Whole-archive so the self-registering commands are linked in.
target_link_libraries(weft PRIVATE -Wl,--whole-archive weft_cli_lib -Wl,--no-whole-archive ${core_libs} weft_proto weft_client weft_runner)

# The renderer example (examples/render_scene) builds with the client library.
add_subdirectory(${PROJECT_SOURCE_DIR}/examples/render_scene ${PROJECT_BINARY_DIR}/examples/render_scene)
