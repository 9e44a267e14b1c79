#pragma once
/// Figures with gnuplot: `msp report` writes a data file and a gnuplot script
/// per figure into the figures folder and runs `gnuplot SCRIPT` there, so a
/// user can restyle a figure by editing the script and running gnuplot again.
/// Only the pngcairo and svg terminals are used: no display is needed.

#include <filesystem>
#include <stdexcept>
#include <string>

#include "reports/error.h"

namespace reports {

/// The absolute path of the gnuplot executable `program` names: a path (with
/// a '/') is taken as given, a bare name is looked up on PATH. PlotError
/// saying how to install it when there is none.
std::filesystem::path find_gnuplot(const std::string& program);

/// Runs `gnuplot SCRIPT` with `dir` as the working directory (so the script's
/// relative data and output file names resolve next to it), stdout discarded.
/// PlotError with gnuplot's stderr when it cannot start, is killed by a
/// signal or exits non-zero.
void run_gnuplot(const std::filesystem::path& gnuplot, const std::filesystem::path& dir, const std::string& script);

/// A gnuplot single-quoted string literal ('' stands for a quote inside).
std::string gp_quote(const std::string& s);

}  // namespace reports
