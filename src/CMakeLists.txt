# One library per layer of DESIGN.md §3; each links only the layers it may depend on.
function(strata_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_library(strata_${name} STATIC ${sources})
  target_include_directories(strata_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(strata_${name} PUBLIC ${M_DEPS})
endfunction()

strata_module(core DEPS PkgConfig::TOMLPP MPI::MPI_CXX)
strata_module(parallel DEPS strata_core MPI::MPI_CXX)
strata_module(mesh DEPS strata_parallel)
strata_module(hydro DEPS strata_core)
strata_module(particles DEPS strata_mesh)
strata_module(io DEPS strata_mesh strata_particles PkgConfig::HDF5)
strata_module(gravity DEPS strata_mesh strata_particles FFTW::fftw3_mpi HYPRE::HYPRE)
strata_module(cosmology DEPS strata_core FFTW::fftw3_mpi PkgConfig::HDF5)

# Problem generators register themselves by name from static initialisers: an object library
# keeps every one of them in the link.
file(GLOB problem_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/problems/*.cpp)
add_library(strata_problems OBJECT ${problem_sources})
target_include_directories(strata_problems PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(strata_problems PUBLIC strata_mesh strata_hydro strata_cosmology)

file(GLOB driver_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/driver/*.cpp)
list(FILTER driver_sources EXCLUDE REGEX ".*/main\\.cpp$")
add_library(strata_driver STATIC ${driver_sources})
target_include_directories(strata_driver PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(strata_driver PUBLIC strata_io strata_hydro strata_gravity strata_particles strata_cosmology strata_mesh)
add_dependencies(strata_driver strata_problems)

# What every program links: the driver and, as object files (never dropped by the linker),
# the registered problem generators.
add_library(strata_all INTERFACE)
target_link_libraries(strata_all INTERFACE strata_driver)
target_sources(strata_all INTERFACE $<TARGET_OBJECTS:strata_problems>)

add_executable(strata driver/main.cpp)
target_link_libraries(strata PRIVATE strata_all)
set_target_properties(strata PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
