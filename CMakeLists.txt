cmake_minimum_required(VERSION 3.18)
project(sieve VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SIEVE_WERROR "Treat warnings as errors" OFF)
option(SIEVE_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SIEVE_BENCH "Build the benchmarks" ON)
option(SIEVE_TESTS "Build the tests" ON)
option(SIEVE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; `make fuzz`)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(GNUInstallDirs)  # before any target names install paths
include(cmake/SieveDependencies.cmake)
include(cmake/SieveWarnings.cmake)

if(SIEVE_FUZZ)
  # Coverage-guided fuzzing (tests/fuzz): every object instrumented for libFuzzer, under ASan and UBSan.
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SIEVE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SIEVE_SANITIZE)
  # Eigen buffers allocated inside Debian's PCL are freed by our code; without these the
  # sanitizer build crashes in Eigen's handmade_aligned_free. -O1 keeps the run time bearable.
  add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src)
add_subdirectory(apps)

# Peers written here from their papers, for the side-by-side tests and benchmarks (not part of Sieve).
if(SIEVE_TESTS OR SIEVE_BENCH)
  add_library(sieve_peers STATIC bench/peers/cloth_simulation_filter.cpp)
  target_link_libraries(sieve_peers PUBLIC sieve_lib)
  target_include_directories(sieve_peers PUBLIC ${PROJECT_SOURCE_DIR}/bench)
  sieve_warnings(sieve_peers)
endif()

if(SIEVE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SIEVE_BENCH)
  add_subdirectory(bench)
endif()
if(SIEVE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

include(cmake/SieveInstall.cmake)
