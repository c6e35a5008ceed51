// The command line shared by every command of `siftservo` and by `siftservo-eval` (CLI11): the
// exit statuses, --help with defaults and exit statuses, --version, "did you mean" for
// misspelled commands and flags, renamed flags with a message, and the checks of input and
// output paths that run before any work starts.
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace siftservo::cli {

/// Exit statuses of every command.
enum Exit : int {
  kOk = 0,            ///< done; every target grasped
  kFailed = 1,        ///< the work ran but a target failed (not converged, not grasped, ...)
  kBadInput = 2,      ///< bad arguments or a bad input file (nothing was done)
  kOutputError = 3,   ///< an output could not be written or the output folder is not usable
  kInterrupted = 130  ///< stopped by SIGINT or SIGTERM (a summary says so)
};

/// The footer of every --help: the exit statuses.
[[nodiscard]] std::string exit_status_text(bool with_target_failure, bool with_interrupt);

/// "siftservo 0.2.0 (git 0123456789ab)".
[[nodiscard]] std::string version_text(const std::string& tool);

/// A bad argument or input (exit 2) or an unusable output path (exit 3), found before any work.
class UsageError : public std::runtime_error {
 public:
  UsageError(int status, const std::string& message) : std::runtime_error(message), status_(status) {}
  [[nodiscard]] int status() const { return status_; }

 private:
  int status_;
};

/// Sets the common parts of a command: the help formatter (defaults shown), --version and the
/// footer with the exit statuses.
void configure(CLI::App& app, const std::string& tool, const std::string& footer);

/// The candidate closest to `word` by edit distance when it is close enough to be a likely
/// misspelling (at most a third of its length, at least 1); nullopt otherwise.
[[nodiscard]] std::optional<std::string> closest(const std::string& word, const std::vector<std::string>& candidates);

/// Flags a command used to take under another name or meaning: name -> the message to show.
using Renamed = std::map<std::string, std::string>;

/// Parses the arguments (argv[0] is the command's name). Returns the exit status when the
/// command ends here: 0 after --help or --version, 2 for a bad argument, with the message, a
/// suggestion for a misspelled flag and where to find the options. nullopt: go on.
/// Flags whose value is optional (--video[=FILE]) never take a following scenario or scene file
/// (*.yaml, *.yml) as their value: `run --video scene.yaml` means the flag and the file.
[[nodiscard]] std::optional<int> parse(CLI::App& app, int argc, char** argv, const Renamed& renamed = {});

/// Prints "NAME: message" to stderr and returns the error's status.
int report(const std::string& name, const UsageError& error);

/// A number option that must be finite: CLI11's ranges let NaN through (both of their
/// comparisons are false), and a caller's "nan" or "inf" would reach the work. Use with check();
/// the help text is unchanged.
extern const CLI::Validator kFinite;
/// A whole number option that must not be negative (CLI11 wraps "-1" into a huge unsigned value).
extern const CLI::Validator kNotNegative;
/// A number in [lo, hi] (NaN refused), without changing the option's help text.
[[nodiscard]] CLI::Validator within(double lo, double hi);

// --- paths, checked before any work ------------------------------------------------------------

/// An existing, readable regular file (exit 2 otherwise, naming the flag and the file): a folder,
/// a FIFO or a device is refused before anything opens it (opening a FIFO would wait for ever).
void check_input_file(const std::filesystem::path& file, const std::string& what);
/// A file that can be created or written: its folder exists (or can be created) and is
/// writable, and it is not a folder (exit 3 otherwise). Creates the folder. (Files written in
/// place, like images and logs; the atomic writes of models and summaries never rename over
/// anything but a regular file.)
void check_output_file(const std::filesystem::path& file, const std::string& what);
/// A name for a file inside an output folder (`--name`): 1 to 200 characters, no '/' or '\\', no
/// control characters, not starting with '.', so that it names a file in that folder and cannot
/// leave it (exit 2 otherwise).
void check_file_name(const std::string& name, const std::string& what);
/// A folder that exists or can be created and is writable (exit 3 otherwise). Creates it.
void check_output_folder(const std::filesystem::path& folder, const std::string& what);

}  // namespace siftservo::cli
