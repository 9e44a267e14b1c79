#pragma once
/// What a file or a name may say where it becomes a path or a line of a
/// generated file (docs/reliability.md, "Hostile names and paths").
///
/// Note [one rule for names]
/// Experiment names and labels become folder names (runs/<label>/seed-<n>,
/// the default --out runs/<name>) and words of the Slurm job script. They are
/// checked once, where the experiment file is read (load_experiment), against
/// one character set: an ASCII letter or digit, then up to 63 letters,
/// digits, '.', '_' or '-'. Such a name is one path component that is neither
/// "." nor "..", needs no quoting in a shell, a TOML key or an #SBATCH line,
/// and two different names are always two different folders. Everything else
/// a generated file holds that a user chose (the --out path, --sbatch-arg
/// values) is escaped by the helpers below, and refused where no escape
/// exists (a control character in an #SBATCH line).

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace experiments {

/// The longest experiment name or label (Note [one rule for names]).
inline constexpr std::size_t kMaxNameLength = 64;

/// Whether `s` is a valid experiment name or label.
bool valid_name(std::string_view s);

/// Throws ConfigFileError "AT: KEY 'excerpt' is not a valid name: ..." unless
/// valid_name(value); `key` is the key it came from ("experiment.name",
/// "experiment.settings").
void check_name(std::string_view value, const std::string& key, const std::string& at);

/// A short, printable excerpt of user input for an error message: control
/// characters and bytes outside printable ASCII as \n, \t, \xNN; at most
/// `max` characters of it, then "... (N bytes)".
std::string excerpt(std::string_view s, std::size_t max = 80);

/// `message` cut to one readable line for stderr: every control character
/// escaped as by excerpt(), at most `max` bytes (error messages quote at most
/// a short excerpt of their input, whatever a caller put in them).
std::string one_line(std::string_view message, std::size_t max = 1000);

/// Whether the path `p`, every symlink in it resolved (as far as it exists),
/// lies inside the folder `root` (resolved the same way) or is `root`.
bool inside(const std::filesystem::path& root, const std::filesystem::path& p);

/// A word for bash: unchanged when it holds only characters that need no
/// quoting, else in single quotes (a ' as '\''). Any byte is safe in it.
std::string sh_quote(std::string_view s);

/// A word for an #SBATCH line as sbatch reads it (src/sbatch/opt.c,
/// _get_argument): unchanged when it holds only letters, digits and
/// "/._-+=:,@%", else in double quotes with '"' and '\\' escaped by a
/// backslash (Note [sbatch quoting]). An #SBATCH line is one line, so a
/// control character (newline included) has no escape: ConfigFileError
/// naming `what`.
std::string sbatch_word(std::string_view s, const std::string& what);

/// A Slurm file name pattern that means the literal path `s`: every '%'
/// doubled (sbatch's filename patterns: "%%" is a '%'). A backslash turns
/// every pattern of the name off, so it is refused: ConfigFileError naming
/// `what`.
std::string slurm_literal_pattern(std::string_view s, const std::string& what);

/// Text for a comment line of a generated script: control characters
/// replaced by '?', so that it can never end the comment.
std::string comment_text(std::string_view s);

}  // namespace experiments
