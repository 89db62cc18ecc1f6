# Fuzzing (docs/stability.md). The property checks live in weft_fuzz_checks, shared by
#  * fuzz_corpus_test: a plain GoogleTest that replays every committed corpus file through the
#    same checks (always built, so CI exercises the corpus without clang), and
#  * fuzz_spec, fuzz_mie: libFuzzer targets, built only with -DWEFT_FUZZ=ON and clang++ (the top
#    CMakeLists then instruments the whole build with -fsanitize=fuzzer-no-link,address,undefined).
add_library(weft_fuzz_checks STATIC fuzz_checks.cpp)
target_include_directories(weft_fuzz_checks PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(weft_fuzz_checks PUBLIC weft_spec weft_thread weft_medium weft_mie weft_base)

weft_test(fuzz_corpus_test SOURCES corpus_replay_test.cpp LIBS weft_fuzz_checks)
target_compile_definitions(fuzz_corpus_test PRIVATE
                           WEFT_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

if(WEFT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "WEFT_FUZZ needs clang++ (libFuzzer): CXX=clang++ cmake -DWEFT_FUZZ=ON ...")
  endif()
  foreach(target fuzz_spec fuzz_mie)
    add_executable(${target} ${target}.cpp)
    target_link_libraries(${target} PRIVATE weft_fuzz_checks)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
