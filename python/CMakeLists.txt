# The Python module `msp` (docs/python.md): the C++ extension `msp._msp`
# (src/, pybind11, one file per topic) and the pure-Python package around it
# (msp/). Both are assembled in BUILD/python/msp/, so the build tree itself is
# importable (PYTHONPATH=BUILD/python, what the pytest suites of test/python/
# use), and installed to MSP_PYTHON_INSTALL_DIR.
#
# Note [which python]: Debian's python3-dev, python3-numpy and python3-pytest
# belong to /usr/bin/python3. A `python3` found first on PATH (pyenv,
# a virtualenv) has neither, and a module built against its headers may not
# load into Debian's interpreter, so /usr/bin/python3 is the default
# (override with -DPython_EXECUTABLE=...).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the msp module is built for")
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  message(STATUS "msp Python module: not built (no Python development files; install python3-dev, "
                 "or configure with -DMSP_PYTHON=OFF to silence this)")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)  # use the Python found above, not pybind11's own search
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "msp Python module: not built (pybind11 not found; install pybind11-dev)")
  return()
endif()
message(STATUS "msp Python module: built for ${Python_EXECUTABLE} (Python ${Python_VERSION}, pybind11 ${pybind11_VERSION})")

# The extension links static libraries of ours, so those are compiled
# position-independent (it changes no floating-point result: Note [floating
# point] in the top CMakeLists.txt governs those).
set(_msp_sources src/module.cpp src/envs.cpp src/vector.cpp)
set(_msp_pic_layers msp_envs)
# Note [python experiments]: msp.train and the run-folder readers
# (src/experiments.cpp) bind the experiments and reports libraries, which
# exist only when the command line's dependencies do (not under
# MSP_LIBRARIES_ONLY); without them the module has the environments alone.
if(TARGET msp_experiments AND TARGET msp_reports)
  list(APPEND _msp_sources src/experiments.cpp)
  # Stand-alone in a unity build (MSP_UNITY): its anonymous-namespace error
  # table shares names with envs.cpp's.
  set_source_files_properties(src/experiments.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  list(APPEND _msp_pic_layers msp_io msp_autograd msp_nn msp_selfplay msp_experiments msp_reports)
  set(_msp_has_experiments ON)
endif()
set_target_properties(${_msp_pic_layers} PROPERTIES POSITION_INDEPENDENT_CODE ON)

# NO_EXTRAS: no LTO or stripping added behind our back; the build type's
# flags (and -ffp-contract=off) are what the module is compiled with.
pybind11_add_module(_msp MODULE NO_EXTRAS ${_msp_sources})
target_include_directories(_msp PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(_msp PRIVATE msp::envs nlohmann_json::nlohmann_json)
if(_msp_has_experiments)
  target_link_libraries(_msp PRIVATE msp::experiments msp::reports)
  target_compile_definitions(_msp PRIVATE MSP_PYTHON_EXPERIMENTS=1)
endif()
set(MSP_PYTHON_BUILD_DIR "${PROJECT_BINARY_DIR}/python" CACHE INTERNAL "The importable msp package of this build")
set(MSP_PYTHON_EXECUTABLE "${Python_EXECUTABLE}" CACHE INTERNAL "The interpreter the msp module is built for")
# The .deb's extra dependencies (cmake/install.cmake): the interpreter whose
# ABI the extension has, and numpy, which the package imports.
math(EXPR _py_next_minor "${Python_VERSION_MINOR} + 1")
set(MSP_DEB_PYTHON_DEPENDS
    "python3 (>= ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}), python3 (<< ${Python_VERSION_MAJOR}.${_py_next_minor}), python3-numpy"
    CACHE INTERNAL "")
set_target_properties(_msp PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${MSP_PYTHON_BUILD_DIR}/msp")

# The pure-Python files, linked beside the extension (an edit shows at once;
# a new file needs a re-configure, which CONFIGURE_DEPENDS triggers).
file(GLOB _py_files CONFIGURE_DEPENDS RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/msp" "${CMAKE_CURRENT_SOURCE_DIR}/msp/*.py")
file(MAKE_DIRECTORY "${MSP_PYTHON_BUILD_DIR}/msp")
foreach(_f ${_py_files})
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/msp/${_f}" "${MSP_PYTHON_BUILD_DIR}/msp/${_f}" COPY_ON_ERROR SYMBOLIC)
endforeach()

configure_file(msp/_version.py.in "${MSP_PYTHON_BUILD_DIR}/msp/_version.py" @ONLY)

# Note [python install dir]: Debian's /usr/bin/python3 imports packages from
# /usr/lib/python3/dist-packages (the .deb's prefix is /usr) and from
# /usr/local/lib/python3.X/dist-packages; another prefix needs PYTHONPATH
# (docs/python.md, "Install").
set(MSP_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the msp Python package, relative to the prefix")
install(TARGETS _msp LIBRARY DESTINATION "${MSP_PYTHON_INSTALL_DIR}/msp" COMPONENT python)
install(DIRECTORY msp/ DESTINATION "${MSP_PYTHON_INSTALL_DIR}/msp" COMPONENT python FILES_MATCHING PATTERN "*.py"
        PATTERN "__pycache__" EXCLUDE)
install(FILES "${MSP_PYTHON_BUILD_DIR}/msp/_version.py" DESTINATION "${MSP_PYTHON_INSTALL_DIR}/msp" COMPONENT python)
