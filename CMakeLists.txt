cmake_minimum_required(VERSION 3.25)
project(weft VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Few options, each with a reason.
option(WEFT_ASAN "Build with AddressSanitizer and UBSan (debugging memory errors)" OFF)
option(WEFT_FUZZ "Build libFuzzer targets (needs clang++)" OFF)
option(WEFT_NATIVE "Tune for this machine's CPU (-march=native); off for portable binaries" OFF)

# Warnings on; floating point stays IEEE: -ffast-math would break the NaN/Inf checks the tests rely
# on, and -ffp-contract=off keeps results bit-identical between builds that do or do not emit FMA.
# -Wno-maybe-uninitialized: g++ 12 reports false positives inside std::variant (StatusOr).
add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter -Wno-maybe-uninitialized
                    -ffp-contract=off -fno-fast-math)
if(WEFT_NATIVE)
  add_compile_options(-march=native)
endif()
if(WEFT_ASAN)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(WEFT_FUZZ)
  # libFuzzer targets (tests/fuzz, docs/stability.md): coverage, ASan and UBSan on all code, UB
  # aborts; the fuzzer's main() is linked into the fuzz targets only. Needs clang++.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(WeftHelpers)

find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(embree 3 CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PNG REQUIRED)

enable_testing()

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(tests)
add_subdirectory(bench)
