# libFuzzer harnesses: a CMake project of its own that builds all of Strata with clang and
# -fsanitize=fuzzer-no-link,address,undefined (cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++).
cmake_minimum_required(VERSION 3.25)
project(strata_fuzz LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang++ for libFuzzer (Debian clang, libclang-rt-14-dev): "
                      "cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(STRATA_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

# The main project, instrumented: no -Werror (clang warns differently from gcc), no -march=native,
# no tests of its own; only the targets the harnesses need are built.
set(CMAKE_MODULE_PATH ${STRATA_ROOT}/cmake)
set(BUILD_TESTING OFF CACHE BOOL "" FORCE)
set(STRATA_WERROR OFF CACHE BOOL "" FORCE)
set(STRATA_NATIVE OFF CACHE BOOL "" FORCE)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(STRATA_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(${STRATA_FUZZ_FLAGS})
add_link_options(-fsanitize=address,undefined)
add_subdirectory(${STRATA_ROOT} strata EXCLUDE_FROM_ALL)

foreach(harness params snapshot checkpoint)
  add_executable(fuzz_${harness} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${harness}.cpp)
  target_link_libraries(fuzz_${harness} PRIVATE strata_all)
  target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
endforeach()
# The checkpoint harness starts from runs of problems/ (its base checkpoints).
target_compile_definitions(fuzz_checkpoint PRIVATE STRATA_SOURCE_DIR="${STRATA_ROOT}")
# The GADGET reader needs only the core and cosmology layers.
add_executable(fuzz_gadget ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_gadget.cpp)
target_link_libraries(fuzz_gadget PRIVATE strata_cosmology)
target_link_options(fuzz_gadget PRIVATE -fsanitize=fuzzer)
# So does the ENZO initial-condition reader.
add_executable(fuzz_enzo_ic ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_enzo_ic.cpp)
target_link_libraries(fuzz_enzo_ic PRIVATE strata_cosmology)
target_link_options(fuzz_enzo_ic PRIVATE -fsanitize=fuzzer)

# The default suite's sanitizer subset (ctest unit.sanitized): the unit tests of the hostile-input
# paths (parameters, snapshots and checkpoints, bad input of every kind) built against the same
# instrumented libraries. The whole suite under GCC's sanitizers is slow.sanitizers.
find_package(GTest REQUIRED)
foreach(test params snapshot bad_input)
  add_executable(sanitized_${test} ${STRATA_ROOT}/tests/unit/test_${test}.cpp ${STRATA_ROOT}/tests/support/mpi_main.cpp)
  target_include_directories(sanitized_${test} PRIVATE ${STRATA_ROOT}/tests/support)
  target_link_libraries(sanitized_${test} PRIVATE strata_all GTest::gtest)
  target_compile_definitions(sanitized_${test} PRIVATE STRATA_SOURCE_DIR="${STRATA_ROOT}")
endforeach()
# Its canary: one deliberate defect per sanitizer, which the subset's script must see reported.
add_executable(sanitized_canary ${STRATA_ROOT}/tests/sanitize/canary.cpp)
