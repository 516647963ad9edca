#pragma once

#include <string>
#include <vector>

namespace regnet {

// Why an optimisation stopped.
enum class TerminationType {
  kConverged,          // step or cost change below tolerance
  kMaxIterations,      // iteration budget used up (the normal end of a fixed
                       // budget)
  kTooFewValidPixels,  // the warp left fewer valid pixels than required; pose
                       // kept
  kFailure,            // the method could not produce a pose (e.g. no matches)
};

const char* TerminationTypeName(TerminationType type);

// One LM iteration (or one step of any iterative method).
struct IterationRecord {
  int level = 0;          // pyramid level, 0 = coarsest
  int iteration = 0;      // within the level
  double cost = 0.0;      // cost before the step
  double new_cost = 0.0;  // cost after the step (equal to cost when rejected)
  double lambda = 0.0;    // damping used for the step
  double step_norm = 0.0;
  int num_valid = 0;  // valid residual pixels
  bool accepted = true;
};

// What one registration did: Ceres-style summary of the run.
struct RegistrationSummary {
  TerminationType termination = TerminationType::kMaxIterations;
  std::string message;  // human-readable reason, e.g. "12 valid pixels < 50"
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int num_iterations = 0;
  double time_ms = 0.0;
  std::vector<IterationRecord> iterations;

  bool usable() const { return termination != TerminationType::kFailure; }
  // One line: termination, iterations, cost initial -> final, time.
  std::string BriefReport() const;
};

}  // namespace regnet
