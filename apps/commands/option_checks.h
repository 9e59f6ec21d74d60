#pragma once
// Checks of option values that CLI11's own validators miss, applied as the command line is
// parsed, before any work starts; a value they refuse is a wrong command line (exit 2), with a
// message naming the option and the value.
//
// Output paths: a run must not compute for an hour and then find that --out names a folder or an
// unwritable place. Numbers: CLI::Range and CLI::PositiveNumber let NaN through (every comparison
// with it is false) and do not bound what a double can hold (--max-dt 1e308 overflowed the
// nanosecond time stamps).

#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

namespace supervins::app {

/// CLI11 check: the value is a file that writeFileAtomically can write (io/atomic_file.h,
/// outputPathProblem: not a folder, its folder exists or can be created, files can be created
/// there).
CLI::Validator writableOutputFile();
/// CLI11 check: the value is a folder that exists or can be created, and files can be created in.
CLI::Validator writableOutputFolder();

/// CLI11 check: the value is a number within [lo, hi] (NaN and inf refused); `unit` for the
/// message, e.g. "s".
CLI::Validator numberWithin(double lo, double hi, const std::string& unit = "");

/// For output paths a command derives from its options (not given on the command line itself):
/// throws CLI::ValidationError(option, "<path>: <problem>") when outputPathProblem finds one.
void requireWritableOutput(const std::filesystem::path& path, const std::string& option);

}  // namespace supervins::app
