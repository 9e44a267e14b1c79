# The installed package (issue #18): `cmake --install` puts the headers
# (include/msp/<layer>/), the four static libraries, the `msp` binary, the
# CMake package (lib/cmake/msp/) and pkg-config files (lib/pkgconfig/) in the
# prefix; `cpack -G DEB` wraps the same install in a Debian package.
# A user's CMakeLists.txt needs only
#   find_package(msp 0.2 REQUIRED COMPONENTS nn)
#   target_link_libraries(app PRIVATE msp::nn)
# (see examples/ and the README, "Using msp as a library").
include(CMakePackageConfigHelpers)

set(MSP_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/msp")
configure_package_config_file("${CMAKE_CURRENT_LIST_DIR}/mspConfig.cmake.in"
                              "${PROJECT_BINARY_DIR}/mspConfig.cmake"
                              INSTALL_DESTINATION "${MSP_INSTALL_CMAKEDIR}")
# 0.x: a minor version may break the API, so 0.2 accepts 0.2.* only.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/mspConfigVersion.cmake"
                                 VERSION "${PROJECT_VERSION}" COMPATIBILITY SameMinorVersion)
# Note [installed FindSuiteSparse]: Debian 12's SuiteSparse (5.12) ships no
# CMake package, so the autograd component's find_dependency(SuiteSparse)
# uses our own find module, installed beside mspConfig.cmake. mspConfig.cmake
# puts its folder first on CMAKE_MODULE_PATH only while it runs.
install(FILES "${PROJECT_BINARY_DIR}/mspConfig.cmake" "${PROJECT_BINARY_DIR}/mspConfigVersion.cmake"
              "${CMAKE_CURRENT_LIST_DIR}/FindSuiteSparse.cmake"
        DESTINATION "${MSP_INSTALL_CMAKEDIR}" COMPONENT dev)

# pkg-config: one file per component (msp-io, msp-autograd, msp-sparse-solve, msp-nn, msp-envs,
# msp-selfplay, and with the command line's libraries msp-experiments and
# msp-reports) and msp.pc for the libraries up to selfplay. Note [relocatable pkg-config]: the
# files compute their prefix from ${pcfiledir}, so the same files serve a
# temporary prefix, /usr/local and the .deb's /usr.
set(MSP_PC_DIR "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
file(RELATIVE_PATH MSP_PC_TO_PREFIX "/prefix/${MSP_PC_DIR}" "/prefix")
set(_msp_pcs msp msp-io msp-autograd msp-sparse-solve msp-nn msp-envs msp-selfplay)
if(TARGET msp_experiments)
  list(APPEND _msp_pcs msp-experiments msp-reports)
endif()
foreach(_pc ${_msp_pcs})
  configure_file("${CMAKE_CURRENT_LIST_DIR}/pkgconfig/${_pc}.pc.in" "${PROJECT_BINARY_DIR}/pkgconfig/${_pc}.pc" @ONLY)
  if(_pc STREQUAL "msp-experiments" OR _pc STREQUAL "msp-reports")
    set(_comp experiments)
  else()
    set(_comp dev)
  endif()
  install(FILES "${PROJECT_BINARY_DIR}/pkgconfig/${_pc}.pc" DESTINATION "${MSP_PC_DIR}" COMPONENT ${_comp})
endforeach()

# Note [installed docs]: the README names docs/*.md, docs/results/*.md and
# examples/ by paths relative to itself, so they are installed beside it in
# share/doc/msp with the same layout, and its paths resolve there too
# (scripts/check-install.sh checks every one). The results' figures and data
# (docs/results/*/, 32 MB) stay in the repository. They go in libmsp-dev
# (Note [deb split]).
install(FILES "${PROJECT_SOURCE_DIR}/README.md" DESTINATION "${CMAKE_INSTALL_DOCDIR}" COMPONENT dev)
file(GLOB _msp_docs CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/docs/*.md")
file(GLOB _msp_result_pages CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/docs/results/*.md")
install(FILES ${_msp_docs} DESTINATION "${CMAKE_INSTALL_DOCDIR}/docs" COMPONENT dev)
install(FILES ${_msp_result_pages} DESTINATION "${CMAKE_INSTALL_DOCDIR}/docs/results" COMPONENT dev)
# Each example is an outside project (CMakeLists.txt and sources); a build
# folder left inside one by hand is not the example's.
install(DIRECTORY "${PROJECT_SOURCE_DIR}/examples/" DESTINATION "${CMAKE_INSTALL_DOCDIR}/examples" COMPONENT dev
        PATTERN "build*" EXCLUDE)

# `cpack -G DEB` (scripts/check-install.sh builds, installs and removes them).
# Note [deb split]: one package per install component, so that a library
# user installs neither the command line nor its dependencies:
#   libmsp-dev              io, autograd, sparse_solve, nn, envs, selfplay:
#                           headers, static libraries, CMake and pkg-config files
#   libmsp-experiments-dev  experiments, reports (their headers include toml++,
#                           their code uses fmt)
#   msp                     the command line (its shared libraries by dpkg-shlibdeps)
#   python3-msp             the Python module
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL dev cli)
if(TARGET msp_experiments)
  list(APPEND CPACK_COMPONENTS_ALL experiments)
endif()
if(TARGET _msp)
  list(APPEND CPACK_COMPONENTS_ALL python)
endif()
set(CPACK_PACKAGE_NAME "msp")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Memory-augmented self-play (arXiv 1805.11016): autograd, nn, environments, self-play libraries and the msp command line")
set(CPACK_PACKAGE_CONTACT "msp developers")
set(CPACK_PACKAGING_INSTALL_PREFIX "/usr")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
# The binaries' shared libraries (fmt, toml++, zstd, zlib, libstdc++) come
# from dpkg-shlibdeps; a library user also compiles against the headers of the
# libraries' public dependencies, hence the -dev packages.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME "libmsp-dev")
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION "libdevel")
set(CPACK_COMPONENT_DEV_DESCRIPTION
    "msp's libraries (autograd, sparse solve, nn, environments, self-play): headers, static libraries, CMake and pkg-config files")
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "libeigen3-dev (>= 3.4), libsuitesparse-dev, nlohmann-json3-dev (>= 3), zlib1g-dev, libzstd-dev, pkg-config")
set(CPACK_DEBIAN_EXPERIMENTS_PACKAGE_NAME "libmsp-experiments-dev")
set(CPACK_DEBIAN_EXPERIMENTS_PACKAGE_SECTION "libdevel")
set(CPACK_COMPONENT_EXPERIMENTS_DESCRIPTION
    "msp's experiment and report libraries: configuration files, run folders, logs, backends, `msp report`")
set(CPACK_DEBIAN_EXPERIMENTS_PACKAGE_DEPENDS "libmsp-dev (= ${PROJECT_VERSION}), libfmt-dev, libtomlplusplus-dev")
set(CPACK_DEBIAN_CLI_PACKAGE_NAME "msp")
set(CPACK_COMPONENT_CLI_DESCRIPTION "the msp command line: train, experiment, report, bench")
set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME "python3-msp")
set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION "python")
set(CPACK_COMPONENT_PYTHON_DESCRIPTION "the msp Python module: environments, vector environments, experiments")
if(TARGET _msp)  # the Python module (python/CMakeLists.txt)
  set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS "${MSP_DEB_PYTHON_DEPENDS}")
endif()
set(CPACK_GENERATOR "DEB")
include(CPack)
