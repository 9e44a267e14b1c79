// The extension module msp._msp. Each topic binds itself (bindings.h); the
// Python package msp (python/msp/) is the interface users import.
#include "bindings.h"

PYBIND11_MODULE(_msp, m) {
  m.doc() = "msp's C++ core (envs/, experiments/, reports/) for the msp package; import msp, not this module";
  msp_python::bind_errors(m);
  msp_python::bind_envs(m);
  msp_python::bind_vector(m);
#ifdef MSP_PYTHON_EXPERIMENTS
  msp_python::bind_experiments(m);
#else
  m.attr("has_experiments") = false;  // Note [python experiments] (python/CMakeLists.txt)
#endif
}
