// Module.cpp — the extension module voxwall._voxwall (the package's __init__.py wraps it).
#include "PyCommon.h"
#include "voxwall/core/Log.h"

namespace py = pybind11;

PYBIND11_MODULE(_voxwall, m) {
    m.doc() = "voxwall: octree-wavelet volume stores, their conversion and rendering";
    m.attr("__version__") = VOXWALL_VERSION;
    // voxwall's log on stderr, as the command's: warnings only (a notebook's cell output would
    // otherwise get the engine's info lines); set_verbosity(1) for them, 2 for debug.
    voxwall::initLogging(0);
    m.def(
        "set_verbosity",
        [](int verbosity) {
            spdlog::default_logger()->set_level(verbosity <= 0   ? spdlog::level::warn
                                                : verbosity == 1 ? spdlog::level::info
                                                                 : spdlog::level::debug);
        },
        py::arg("verbosity"), "0: warnings (default), 1: info, 2: debug (on stderr)");
    voxwall::python::bindErrors(m);
    voxwall::python::bindStore(m);
    voxwall::python::bindConvert(m);
    voxwall::python::bindRender(m);
}
