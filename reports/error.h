#pragma once
/// The report layer's errors (exit 2 at the command line).

#include "experiments/error.h"

namespace reports {

/// Root of the report layer's errors: its inputs are bad (an experiment
/// folder whose runs do not read back, a statistic of an empty sample).
class Error : public experiments::InputError {
 public:
  using experiments::InputError::InputError;
};

/// An experiment folder `msp report` cannot report: a run that is not its
/// label's, no target episode anywhere, a malformed [report] request.
class ReportInputError : public Error {
 public:
  using Error::Error;
};

/// gnuplot is missing, cannot be started, or failed on a script.
class PlotError : public Error {
 public:
  using Error::Error;
};

/// A results page cannot be rendered: a malformed template or manifest, a
/// placeholder naming data that is not there, a numeral outside placeholders.
class RenderError : public Error {
 public:
  using Error::Error;
};

}  // namespace reports
