cmake_minimum_required(VERSION 3.25)
project(strata LANGUAGES C CXX VERSION 0.1.0)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)

option(STRATA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STRATA_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(STRATA_WERROR "Treat warnings as errors" ON)
# Debian's shared HDF5 pulls in curl, GnuTLS, OpenSSL, Kerberos and LDAP at load time: 23 ms of CPU
# for every process, more than a whole 1D run (docs/accuracy.md). Its static archive (and hypre's,
# FFTW's) link only what Strata calls; Open MPI stays shared.
option(STRATA_STATIC_DEPS "Link HDF5, hypre and FFTW from their static archives where installed" ON)

add_compile_options(-Wall -Wextra)
if(STRATA_WERROR)
  add_compile_options(-Werror)
endif()
# Results must not depend on how the compiler vectorises a loop: no contraction into FMA,
# so a cell computes the same bits whichever patch, pencil or lane it falls in.
add_compile_options(-ffp-contract=off)
# sqrt without the errno branch, so loops with square roots vectorise; IEEE results unchanged.
add_compile_options(-fno-math-errno)
if(STRATA_NATIVE AND NOT STRATA_SANITIZE)
  add_compile_options(-march=native)
endif()
if(STRATA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-openmpi)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(FFTW REQUIRED)
find_package(HYPRE REQUIRED)
if(STRATA_STATIC_DEPS)
  include(StaticDeps)
endif()
find_package(GTest REQUIRED)
find_package(benchmark QUIET)

add_subdirectory(src)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
