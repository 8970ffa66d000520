// The extension module ssme._ssme (docs/python.md): the library's cameras, topologies, metrics,
// adapters and evaluation run. The package ssme (python/ssme/) wraps it.

#include "benchmark/results.h"
#include "core/error.h"
#include "python/src/bindings.h"

PYBIND11_MODULE(_ssme, m) {
  namespace py = pybind11;
  m.doc() = "The FlowFace SSME benchmark's C++ core (ssme_benchmark).";
  // The library's messages name the file and the line or frame; they pass through unchanged.
  py::register_exception<ssme::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<ssme::UsageError>(m, "UsageError", PyExc_ValueError);
  ssme::python::BindCameras(m);
  ssme::python::BindTopology(m);
  ssme::python::BindMetrics(m);
  ssme::python::BindData(m);
  m.attr("tool_version") = ssme::ToolVersion();
}
