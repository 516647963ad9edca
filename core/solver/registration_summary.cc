#include "core/solver/registration_summary.h"

#include <cstdio>

namespace regnet {

const char* TerminationTypeName(TerminationType type) {
  switch (type) {
    case TerminationType::kConverged:
      return "converged";
    case TerminationType::kMaxIterations:
      return "max_iterations";
    case TerminationType::kTooFewValidPixels:
      return "too_few_valid_pixels";
    case TerminationType::kFailure:
      return "failure";
  }
  return "unknown";
}

std::string RegistrationSummary::BriefReport() const {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer),
                "%s after %d iterations, cost %.6g -> %.6g, %.1f ms%s%s",
                TerminationTypeName(termination), num_iterations, initial_cost,
                final_cost, time_ms, message.empty() ? "" : ": ",
                message.c_str());
  return buffer;
}

}  // namespace regnet
