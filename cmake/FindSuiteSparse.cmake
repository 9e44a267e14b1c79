# FindSuiteSparse: Debian 12 ships SuiteSparse 5.12 without CMake package files,
# so locate the headers and libraries of the components we use.
#
# Components: CHOLMOD, UMFPACK. Defines the imported targets
# SuiteSparse::CHOLMOD and SuiteSparse::UMFPACK (each with its dependencies).
include(FindPackageHandleStandardArgs)

find_path(SuiteSparse_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_CONFIG_LIBRARY suitesparseconfig)
find_library(SuiteSparse_AMD_LIBRARY amd)
find_library(SuiteSparse_COLAMD_LIBRARY colamd)
find_library(SuiteSparse_CAMD_LIBRARY camd)
find_library(SuiteSparse_CCOLAMD_LIBRARY ccolamd)
find_library(SuiteSparse_CHOLMOD_LIBRARY cholmod)
find_library(SuiteSparse_UMFPACK_LIBRARY umfpack)

set(_ss_required SuiteSparse_INCLUDE_DIR SuiteSparse_CONFIG_LIBRARY SuiteSparse_AMD_LIBRARY
    SuiteSparse_COLAMD_LIBRARY)
foreach(_c IN LISTS SuiteSparse_FIND_COMPONENTS)
  if(SuiteSparse_${_c}_LIBRARY)
    set(SuiteSparse_${_c}_FOUND TRUE)
  endif()
endforeach()

find_package_handle_standard_args(SuiteSparse REQUIRED_VARS ${_ss_required} HANDLE_COMPONENTS)

if(SuiteSparse_FOUND AND NOT TARGET SuiteSparse::Config)
  add_library(SuiteSparse::Config UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::Config PROPERTIES
    IMPORTED_LOCATION "${SuiteSparse_CONFIG_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}")
  foreach(_lib AMD COLAMD CAMD CCOLAMD)
    if(SuiteSparse_${_lib}_LIBRARY)
      add_library(SuiteSparse::${_lib} UNKNOWN IMPORTED)
      set_target_properties(SuiteSparse::${_lib} PROPERTIES
        IMPORTED_LOCATION "${SuiteSparse_${_lib}_LIBRARY}"
        INTERFACE_LINK_LIBRARIES SuiteSparse::Config)
    endif()
  endforeach()
  if(SuiteSparse_CHOLMOD_FOUND)
    add_library(SuiteSparse::CHOLMOD UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::CHOLMOD PROPERTIES
      IMPORTED_LOCATION "${SuiteSparse_CHOLMOD_LIBRARY}"
      INTERFACE_LINK_LIBRARIES "SuiteSparse::AMD;SuiteSparse::COLAMD;SuiteSparse::CAMD;SuiteSparse::CCOLAMD;SuiteSparse::Config")
  endif()
  if(SuiteSparse_UMFPACK_FOUND)
    add_library(SuiteSparse::UMFPACK UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::UMFPACK PROPERTIES
      IMPORTED_LOCATION "${SuiteSparse_UMFPACK_LIBRARY}"
      INTERFACE_LINK_LIBRARIES "SuiteSparse::CHOLMOD;SuiteSparse::AMD;SuiteSparse::Config")
  endif()
endif()
mark_as_advanced(SuiteSparse_INCLUDE_DIR)
