# Point the imported targets of HDF5, hypre and FFTW at the libraries' static archives, when the
# packages ship them (Debian's -dev packages do). A missing archive leaves that library shared.
function(strata_static_archive out name)
  find_library(${out} NAMES lib${name}.a HINTS ${ARGN} NO_CACHE)
  set(${out} "${${out}}" PARENT_SCOPE)
endfunction()

# HDF5: the archive needs its compression filters (szip, zlib), dl and libm, and MPI.
strata_static_archive(STRATA_HDF5_A hdf5 ${HDF5_LIBRARY_DIRS})
if(STRATA_HDF5_A)
  set_target_properties(PkgConfig::HDF5 PROPERTIES INTERFACE_LINK_LIBRARIES
                        "${STRATA_HDF5_A};sz;z;dl;m;MPI::MPI_C")
  message(STATUS "HDF5: static ${STRATA_HDF5_A}")
else()
  message(STATUS "HDF5: no static archive next to ${HDF5_LIBRARY_DIRS}, linking it shared")
endif()

get_filename_component(strata_hypre_dir "${HYPRE_LIBRARY}" DIRECTORY)
strata_static_archive(STRATA_HYPRE_A HYPRE ${strata_hypre_dir})
if(STRATA_HYPRE_A)
  set_target_properties(HYPRE::HYPRE PROPERTIES IMPORTED_LOCATION "${STRATA_HYPRE_A}"
                        INTERFACE_LINK_LIBRARIES "MPI::MPI_C;m")
  message(STATUS "hypre: static ${STRATA_HYPRE_A}")
endif()

get_filename_component(strata_fftw_dir "${FFTW_LIBRARY}" DIRECTORY)
strata_static_archive(STRATA_FFTW_A fftw3 ${strata_fftw_dir})
strata_static_archive(STRATA_FFTW_MPI_A fftw3_mpi ${strata_fftw_dir})
if(STRATA_FFTW_A AND STRATA_FFTW_MPI_A)
  set_target_properties(FFTW::fftw3 PROPERTIES IMPORTED_LOCATION "${STRATA_FFTW_A}" INTERFACE_LINK_LIBRARIES "m")
  set_target_properties(FFTW::fftw3_mpi PROPERTIES IMPORTED_LOCATION "${STRATA_FFTW_MPI_A}"
                        INTERFACE_LINK_LIBRARIES "FFTW::fftw3;MPI::MPI_C")
  message(STATUS "FFTW: static ${STRATA_FFTW_A}, ${STRATA_FFTW_MPI_A}")
endif()
