#pragma once

namespace regnet {

// One function per `regnet` subcommand (COLMAP's pattern). argv[0] is the
// subcommand name; each parses its flags into the command's options struct and
// calls the function that does the work (XxxCommand in tools/xxx_command.h,
// which tests also call directly). Each returns the process exit code, prints
// `--help`, and turns a regnet::Error into one line on stderr and a non-zero
// code.
int RunInfo(int argc, char** argv);
int RunConvert(int argc, char** argv);
int RunSynth(int argc, char** argv);
int RunRegister(int argc, char** argv);
int RunTrain(int argc, char** argv);
int RunEval(int argc, char** argv);
int RunEvalMerge(int argc, char** argv);
int RunRender(int argc, char** argv);
int RunLandscape(int argc, char** argv);
int RunView(int argc, char** argv);
int RunVersion(int argc, char** argv);

// The dispatcher behind main(): `regnet <command> [args]`, `regnet help`,
// `regnet version`.
int RunRegnet(int argc, char** argv);

}  // namespace regnet
