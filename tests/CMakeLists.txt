# ctest labels: unit, regression, mpi, slow (DESIGN.md §4).
set(STRATA_MPI_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
# A test whose input is missing fails, unless STRATA_ALLOW_MISSING_INPUTS=1 opts out; its program then
# exits with this status, which ctest reports as "not run" (tests/support/not_run.hpp).
set(STRATA_NOT_RUN_STATUS 77)
# Instrumented code runs several times slower (docs/running.md, Sanitizers): in a STRATA_SANITIZE
# build the tests' time limits scale by this factor (what the tests check is unchanged).
if(STRATA_SANITIZE)
  set(STRATA_TIMEOUT_SCALE 5)
else()
  set(STRATA_TIMEOUT_SCALE 1)
endif()

add_library(strata_test_main STATIC support/mpi_main.cpp)
target_link_libraries(strata_test_main PUBLIC strata_all GTest::gtest)
target_include_directories(strata_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
# GCC 12 with -fsanitize=address (STRATA_SANITIZE) reports -Wmaybe-uninitialized inside <regex>
# (std::function moves in _NFA::_M_insert_subexpr_*), which it does not without the
# instrumentation: a false positive of the instrumented code, in the tests that use std::regex
# (the libraries do not). Still printed there, but not an error.
if(STRATA_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(strata_test_main PUBLIC -Wno-error=maybe-uninitialized)
endif()

# Every tests/unit/test_NAME.cpp is one GoogleTest program, run as test unit.NAME.
file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(src ${unit_sources})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^test_" "" short ${name})
  add_executable(unit_${short} ${src})
  target_link_libraries(unit_${short} PRIVATE strata_test_main)
  target_compile_definitions(unit_${short} PRIVATE STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME unit.${short} COMMAND unit_${short})
  set_tests_properties(unit.${short} PROPERTIES LABELS unit ENVIRONMENT "${STRATA_MPI_ENV}"
                       SKIP_RETURN_CODE ${STRATA_NOT_RUN_STATUS})
endforeach()

# The sanitizer build's self-check (tests/sanitize/run_sanitizers.sh): one deliberate defect per
# sanitizer, which must be reported.
if(STRATA_SANITIZE)
  add_executable(sanitizer_canary sanitize/canary.cpp)
endif()

add_subdirectory(regression)
if(benchmark_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/perf/CMakeLists.txt)
  add_subdirectory(perf)
endif()
