#pragma once
/// The experiment layer's errors: one hierarchy, which the command line maps
/// to its exit codes in one place (bin/main.cpp).
///
///   Error                  root
///     InputError           bad input: a file, a folder, an engine refused (exit 2)
///       ConfigFileError    a configuration or experiment file, a --set
///       DamagedRunError    a run folder whose files disagree with its checkpoint
///       LogError           a log or exploration file that does not read back
///     IoError              an output could not be written (exit 4)
///     Interrupted          SIGINT / SIGTERM stopped a run (exit 128 + signal)

#include <stdexcept>
#include <string>

namespace experiments {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input: an experiment or config file, a run or experiment folder (in
/// use, of another experiment, outside the experiment folder), a backend's
/// engine that is missing or refused the submission.
class InputError : public Error {
 public:
  using Error::Error;
};

/// A configuration or experiment file, a `--set`, a name: the message names
/// the file, the line, the key and what is allowed.
class ConfigFileError : public InputError {
 public:
  using InputError::InputError;
};

/// A run folder whose files disagree with what its checkpoint accounts for
/// (a log shorter than the checkpoint's offset, or missing, or a file
/// replaced by a folder or a link): resuming it would have to invent what is
/// missing, so it is refused, naming the run and how to recover.
class DamagedRunError : public InputError {
 public:
  using InputError::InputError;
};

/// A log.jsonl or exploration.jsonl line that does not read back, named by
/// file and line.
class LogError : public InputError {
 public:
  using InputError::InputError;
};

/// An output file or folder could not be created or written (unwritable
/// folder, full disk, file size limit, I/O error). What was written before
/// stays valid (docs/reliability.md).
class IoError : public Error {
 public:
  using Error::Error;
};

/// SIGINT or SIGTERM stopped a run at a batch boundary, after its checkpoint
/// was written: it resumes exactly. `signal` is the signal's number.
class Interrupted : public Error {
 public:
  Interrupted(int signal, const std::string& what) : Error(what), signal(signal) {}
  int signal;
};

}  // namespace experiments
