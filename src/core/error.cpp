#include "core/error.h"

namespace edac {

NonFiniteError::NonFiniteError(long long step, const std::string& quantity)
    : Error("non-finite " + quantity + " at update " + std::to_string(step) +
            "; training stopped (lower the learning rates, check the dataset, or resume from the last checkpoint)"),
      step_(step),
      quantity_(quantity) {}

}  // namespace edac
