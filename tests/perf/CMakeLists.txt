# Google Benchmark kernels: figures for docs/performance.md, not timed tests.
add_executable(perf_hydro perf_hydro.cpp)
target_link_libraries(perf_hydro PRIVATE strata_all benchmark::benchmark)

add_executable(perf_sedov_front sedov_front.cpp)
target_link_libraries(perf_sedov_front PRIVATE strata_all)

# The Evrard energy budget per root step (docs/gravity.md): a study tool, not a test.
add_executable(perf_evrard_budget evrard_budget.cpp)
target_link_libraries(perf_evrard_budget PRIVATE strata_all)
target_compile_definitions(perf_evrard_budget PRIVATE STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(perf_particles perf_particles.cpp)
target_link_libraries(perf_particles PRIVATE strata_all benchmark::benchmark)
target_include_directories(perf_particles PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

add_executable(perf_gravity perf_gravity.cpp)
target_link_libraries(perf_gravity PRIVATE strata_all FFTW::fftw3_mpi)

add_executable(perf_mesh perf_mesh.cpp)
target_link_libraries(perf_mesh PRIVATE strata_all benchmark::benchmark)

# L1 of the six shock tubes at N = 100 and 200 under given overrides (docs/accuracy.md, ENZO table).
add_executable(perf_shock_tube_scan shock_tube_scan.cpp)
target_link_libraries(perf_shock_tube_scan PRIVATE strata_all)
target_include_directories(perf_shock_tube_scan PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(perf_shock_tube_scan PRIVATE STRATA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
