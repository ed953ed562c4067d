// Visits every field of some state by name: a learner's weights, optimiser moments, counters
// and random streams, or a run's position. Saving copies out, loading copies in, so one
// visit() function written beside the state is its whole encoding (io/state_file.h stores the
// fields; names and sizes are the state's contract with its files).
#pragma once
#include <limits>
#include <span>
#include <string>

#include "core/error.h"
#include "core/rng.h"

namespace edac {

class StateVisitor {
 public:
  virtual ~StateVisitor() = default;
  virtual void tensor(const std::string& name, std::span<float> values) = 0;
  virtual void counter(const std::string& name, long long& value) = 0;
  virtual void scalar(const std::string& name, float& value) = 0;   // exact bits
  virtual void real(const std::string& name, double& value) = 0;    // exact bits
  virtual void flag(const std::string& name, bool& value) = 0;
  virtual void text(const std::string& name, std::string& value) = 0;
  virtual void rng(const std::string& name, Rng& rng) = 0;
};

// A field of a narrower integer type through counter(); a loaded value outside the type's
// range is an error, never a wrapped number.
template <class Int>
void visit_integer(StateVisitor& visitor, const std::string& name, Int& value) {
  long long v = value;
  visitor.counter(name, v);
  if (v < static_cast<long long>(std::numeric_limits<Int>::min()) ||
      v > static_cast<long long>(std::numeric_limits<Int>::max()))
    throw Error("state field '" + name + "' = " + std::to_string(v) + " is out of range");
  value = static_cast<Int>(v);
}

}  // namespace edac
