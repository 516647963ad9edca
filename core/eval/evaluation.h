#pragma once

// The evaluation of docs/PROTOCOL.md: DeMoN's motion (and depth) errors from
// the identity start and RegNet's convergence study (N distorted starts per
// pair), every method on exactly the same trials; per-pair results stored so
// runs resume, shard and merge; per-method, per-file summaries, JSON / Markdown
// / CSV / HTML reports. Torch-free: methods come through RegistrationMethod and
// a factory.
//
// The parts, each in its own header:
//   eval_options.h  what a run does (methods, mode, trials, preset, shards)
//   eval_input.h    a data file as the evaluation sees it
//   eval_trial.h    the trials of one pair and their errors
//   eval_summary.h  per-method, per-file summaries of trial records
//   eval_json.h     the pair files and the JSON reports
//   eval_report.h   the report and its Markdown / CSV files
//   eval_html.h     the report as one self-contained HTML page
//   eval_run.h      a run over data files (selection, resume, threads)
//   eval_merge.h    merging evaluation directories

#include "core/eval/eval_html.h"
#include "core/eval/eval_input.h"
#include "core/eval/eval_json.h"
#include "core/eval/eval_merge.h"
#include "core/eval/eval_options.h"
#include "core/eval/eval_report.h"
#include "core/eval/eval_run.h"
#include "core/eval/eval_summary.h"
#include "core/eval/eval_trial.h"
