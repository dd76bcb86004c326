// plancc.sim._engine: the native trial engine as a Python module (pybind11).
// One function does the work, run_batch(batch JSON) -> results JSON; the
// Python side is plancc.sim.native. Bad input raises ValueError (BadInput
// derives from std::invalid_argument, which pybind11 maps to it).
#include "internal.hpp"

#include <chipmunk/chipmunk.h>
#include <fcntl.h>
#include <pybind11/pybind11.h>
#include <unistd.h>

#include <cstdio>

namespace py = pybind11;

namespace {

// Debian's libchipmunk is built without NDEBUG, and its first cpSpaceNew in
// a process prints "Initializing cpSpace - Chipmunk v7.0.3 (Debug Enabled)"
// on standard output, which would land in `plancc compile --json`. The
// module makes that first space itself, at import, with the GIL held and
// standard output sent to /dev/null for the moment (forked workers inherit
// the "already said" flag). With a Chipmunk built with NDEBUG it is a no-op.
void quiet_first_space() {
  std::fflush(stdout);
  const int saved = dup(1);
  const int devnull = open("/dev/null", O_WRONLY);
  if (saved >= 0 && devnull >= 0 && dup2(devnull, 1) >= 0) {
    cpSpaceFree(cpSpaceNew());
    std::fflush(stdout);
    dup2(saved, 1);
  }
  if (devnull >= 0) close(devnull);
  if (saved >= 0) close(saved);
}

}  // namespace

#ifndef PLANCC_ENGINE_VERSION
#error "PLANCC_ENGINE_VERSION is set by CMakeLists.txt"
#endif
#ifndef PLANCC_CHIPMUNK_BUILD
#define PLANCC_CHIPMUNK_BUILD "unknown"
#endif

PYBIND11_MODULE(_engine, m) {
  quiet_first_space();
  m.doc() = "The native trial engine of plancc.sim (docs/simulation.md): run_batch(text) -> text.";
  m.attr("ENGINE_VERSION") = PLANCC_ENGINE_VERSION;
  m.attr("CHIPMUNK_VERSION") = cpVersionString;
  // where the Chipmunk library came from and how it was built (docs/simulation.md)
  m.attr("CHIPMUNK_BUILD") = PLANCC_CHIPMUNK_BUILD;
  // whether a failed check inside Chipmunk is a failed trial rather than an abort (messages.cpp)
  m.attr("CATCHES_CHIPMUNK_CHECKS") = plancc::CATCHES_CHIPMUNK_CHECKS;
  m.def(
      "failed_check_message",
      []() -> std::string {
        if (!plancc::CATCHES_CHIPMUNK_CHECKS) return "";
        cpBody* body = cpBodyNew(1.0, 1.0);
        std::string what;
        try {
          cpBodySetMass(body, -1.0);   // Chipmunk checks this in every build
        } catch (const plancc::ChipmunkError& e) {
          what = e.what();
        }
        cpBodyFree(body);
        return what;
      },
      "The message of a check that fails inside Chipmunk, caught (a self-test; empty if not caught).");
  m.def(
      "run_batch",
      [](const std::string& text) {
        std::string out;
        {
          py::gil_scoped_release free_python;   // the trials touch no Python object
          out = plancc::run_batch_json(text);
        }
        return py::bytes(out);
      },
      py::arg("batch"),
      "Run a batch of trials (JSON text, format plancc-native-batch 1); the results as JSON bytes.");
}
