#pragma once

#include <string>

#include "core/eval/evaluation.h"

namespace regnet {

// `regnet eval` with the methods created by `factory` (empty = the registered
// methods, CreateRegistrationMethod). RunEval calls it with an empty factory;
// tests inject test-local methods.
int RunEvalWithFactory(int argc, char** argv, const MethodFactory& factory);

// Draws DIR/cdf_<file>.png and DIR/success_by_bin_<file>.png through
// viz/chart.h for every data file of the report. Returns false (and draws
// nothing) without an X display; `why` then says so.
bool WriteEvaluationCharts(const EvaluationReport& report,
                           const std::string& out_dir, std::string* why);

}  // namespace regnet
