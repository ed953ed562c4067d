// How engine errors reach Python: every edac::Error becomes edac.Error, a ValueError with the
// same message; a path that does not exist becomes FileNotFoundError with the engine's message.
#pragma once
#include <pybind11/pybind11.h>

#include <filesystem>
#include <string>

#include "core/error.h"

namespace edac::python {

// Thrown by the bindings for a missing file; translated to FileNotFoundError.
class MissingFile : public Error {
 public:
  using Error::Error;
};

// Runs `f`, which reads `path`; an edac::Error while `path` does not exist becomes MissingFile.
template <class F>
auto reading(const std::string& path, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const MissingFile&) {
    throw;
  } catch (const Error& e) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw MissingFile(e.what());
    throw;
  }
}

}  // namespace edac::python
