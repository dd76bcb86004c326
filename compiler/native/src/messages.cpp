// Chipmunk's debug checks, caught. Debian's libchipmunk is built without
// NDEBUG: its checks (cpAssertSoft, cpAssertWarn, and the hard ones every
// build has) call cpMessage, and an error is followed by abort(), which
// would end the Python process (a calibration's worker, the whole pool).
// The library calls cpMessage through its PLT, and this module comes first
// in the library's symbol lookup (it is the object that loaded it), so the
// cpMessage below is the one called: a warning is dropped, as in a build
// with NDEBUG (pymunk's); an error is thrown as ChipmunkError, which
// run_trial turns into a failed trial (a RuntimeError in Python) instead of
// the abort. Only with the system library (PLANCC_CATCH_CHIPMUNK_CHECKS);
// a Chipmunk compiled here has its own cpMessage and no debug checks.
#include "internal.hpp"

#include <cstdarg>
#include <cstdio>
#include <string>

#ifdef PLANCC_CATCH_CHIPMUNK_CHECKS

extern "C" __attribute__((visibility("default"))) void cpMessage(const char* condition, const char* file,
                                                                 int line, int isError, int isHardError,
                                                                 const char* message, ...) {
  if (!isError) return;
  char text[400];
  va_list args;
  va_start(args, message);
  std::vsnprintf(text, sizeof text, message, args);
  va_end(args);
  char where[300];
  std::snprintf(where, sizeof where, " (%s, %s:%d)", condition, file, line);
  throw plancc::ChipmunkError(std::string("Chipmunk ") + (isHardError ? "" : "debug ") + "check failed: " +
                              text + where);
}

namespace plancc {
const bool CATCHES_CHIPMUNK_CHECKS = true;
}

#else

namespace plancc {
const bool CATCHES_CHIPMUNK_CHECKS = false;
}

#endif
