// The shared command line, see cli.hpp.
#include "siftservo/cli/cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>

#include "siftservo/cli/version.hpp"

namespace siftservo::cli {

std::string exit_status_text(bool with_target_failure, bool with_interrupt) {
  std::string text = "Exit status: 0 ok";
  if (with_target_failure) text += ", 1 a target failed (see summary.json)";
  text += ", 2 bad input (arguments, scenario, textures), 3 an output could not be written";
  if (with_interrupt) text += ", 130 interrupted by SIGINT or SIGTERM (the summary says so)";
  return text + ".";
}

std::string version_text(const std::string& tool) {
  return tool + " " + tool_version() + " (git " + git_revision() + ")";
}

void configure(CLI::App& app, const std::string& tool, const std::string& footer) {
  app.set_version_flag("--version", version_text(tool));
  app.option_defaults()->always_capture_default();
  app.get_formatter()->column_width(34);
  app.get_formatter()->label("REQUIRED", "(required)");
  app.footer(footer);
}

std::optional<std::string> closest(const std::string& word, const std::vector<std::string>& candidates) {
  // Edit distance with transpositions (optimal string alignment): "rnu" is one step from "run".
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
      for (std::size_t j = 1; j <= b.size(); ++j) {
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0U : 1U)});
        if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
          d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    return d[a.size()][b.size()];
  };
  std::optional<std::string> best;
  std::size_t best_distance = std::max<std::size_t>(1, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = distance(word, c);
    // A prefix of a longer name (--fram for --frames) counts as close as well.
    const bool prefix = word.size() >= 3 && c.rfind(word, 0) == 0;
    const std::size_t score = prefix ? std::min<std::size_t>(d, 1) : d;
    if (score < best_distance) {
      best_distance = score;
      best = c;
    }
  }
  return best;
}

namespace {

std::vector<std::string> long_flags(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
  }
  return names;
}

std::vector<std::string> short_flags(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& n : o->get_snames()) names.push_back("-" + n);
  }
  return names;
}

}  // namespace

std::optional<int> parse(CLI::App& app, int argc, char** argv, const Renamed& renamed) {
  const std::string name = app.get_name();
  auto bad = [&](const std::string& message) {
    std::cerr << name << ": " << message << "\n(see '" << name << " --help' for the options)\n";
    return std::optional<int>(kBadInput);
  };
  // Unknown and renamed flags first, with a suggestion (CLI11 would only say "not expected").
  const std::vector<std::string> longs = long_flags(app);
  std::vector<std::string> candidates = longs;
  for (const auto& [flag, message] : renamed) candidates.push_back(flag);
  const std::vector<std::string> shorts = short_flags(app);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") break;
    if (a.rfind("--", 0) == 0) {
      const std::string flag = a.substr(0, a.find('='));
      if (const auto r = renamed.find(flag); r != renamed.end()) return bad(flag + ": " + r->second);
      if (std::find(longs.begin(), longs.end(), flag) != longs.end()) continue;
      const auto guess = closest(flag, candidates);
      return bad("unknown option '" + flag + "'" + (guess ? "; did you mean '" + *guess + "'?" : std::string()));
    }
    // Short flags: "-h"; a value such as "-50,-60,50" (a negative number) is not a flag.
    if (a.size() == 2 && a[0] == '-' && std::isalpha(static_cast<unsigned char>(a[1])) != 0 &&
        std::find(shorts.begin(), shorts.end(), a) == shorts.end())
      return bad("unknown option '" + a + "'");
  }
  // An optional-value flag right before a scene file: the flag goes last, so that the file stays
  // the positional argument.
  std::vector<char*> args(argv, argv + argc);
  auto is_scene = [](const std::string& a) { return a.ends_with(".yaml") || a.ends_with(".yml"); };
  for (std::size_t i = 1; i + 1 < args.size(); ++i) {
    const std::string a = args[i];
    if (a.rfind("--", 0) != 0 || a.find('=') != std::string::npos || !is_scene(args[i + 1])) continue;
    const CLI::Option* o = app.get_option_no_throw(a);
    if (o == nullptr || o->get_expected_min() != 0 || o->get_expected_max() != 1) continue;
    char* flag = args[i];
    args.erase(args.begin() + static_cast<std::ptrdiff_t>(i));
    args.push_back(flag);
    break;
  }
  try {
    app.parse(static_cast<int>(args.size()), args.data());
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return kOk;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return kOk;
  } catch (const CLI::CallForVersion&) {
    std::cout << app.version() << "\n";
    return kOk;
  } catch (const CLI::ParseError& e) {
    return bad(e.what());
  }
  return std::nullopt;
}

int report(const std::string& name, const UsageError& error) {
  std::cerr << name << ": " << error.what() << "\n";
  return error.status();
}

void check_input_file(const std::filesystem::path& file, const std::string& what) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(status)) throw UsageError(kBadInput, what + ": " + file.string() + ": no such file");
  if (std::filesystem::is_directory(status))
    throw UsageError(kBadInput, what + ": " + file.string() + ": is a folder, not a file");
  if (!std::filesystem::is_regular_file(status))
    throw UsageError(kBadInput, what + ": " + file.string() + ": is not a regular file (a device, FIFO or socket)");
  std::ifstream in(file);
  if (!in) throw UsageError(kBadInput, what + ": " + file.string() + ": cannot be read: " + std::strerror(errno));
}

void check_output_folder(const std::filesystem::path& folder, const std::string& what) {
  std::error_code ec;
  const std::filesystem::path f = folder.empty() ? std::filesystem::path(".") : folder;
  if (std::filesystem::exists(f, ec) && !std::filesystem::is_directory(f, ec))
    throw UsageError(kOutputError, what + ": " + f.string() + ": exists and is not a folder");
  std::filesystem::create_directories(f, ec);
  if (ec) throw UsageError(kOutputError, what + ": " + f.string() + ": cannot create the folder: " + ec.message());
  if (::access(f.c_str(), W_OK | X_OK) != 0)
    throw UsageError(kOutputError, what + ": " + f.string() + ": folder is not writable: " + std::strerror(errno));
}

void check_output_file(const std::filesystem::path& file, const std::string& what) {
  std::error_code ec;
  if (file.empty()) throw UsageError(kBadInput, what + ": empty file name");
  if (std::filesystem::is_directory(file, ec))
    throw UsageError(kOutputError, what + ": " + file.string() + ": is a folder, not a file");
  check_output_folder(file.parent_path(), what);
  // A FIFO or a socket would block the write (or feed another program); a device such as
  // /dev/null is written as itself, never replaced.
  const auto type = std::filesystem::status(file, ec).type();
  if (type == std::filesystem::file_type::fifo || type == std::filesystem::file_type::socket)
    throw UsageError(kOutputError, what + ": " + file.string() + ": is a " +
                                       (type == std::filesystem::file_type::fifo ? "FIFO" : "socket") +
                                       ", not a file (the write would block)");
  if (std::filesystem::exists(file, ec) && ::access(file.c_str(), W_OK) != 0)
    throw UsageError(kOutputError, what + ": " + file.string() + ": cannot be replaced: " + std::strerror(errno));
}

const CLI::Validator kFinite(
    [](std::string& input) -> std::string {
      double value = 0.0;
      if (!CLI::detail::lexical_cast(input, value) || !std::isfinite(value))
        return "a finite number is needed, got '" + input + "'";
      return {};
    },
    "");

const CLI::Validator kNotNegative(
    [](std::string& input) -> std::string {
      const std::size_t start = input.find_first_not_of(" \t");
      if (start != std::string::npos && input[start] == '-') return "must not be negative, got '" + input + "'";
      return {};
    },
    "");

CLI::Validator within(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& input) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(input, value) || !(value >= lo && value <= hi)) {
          std::ostringstream os;
          os << "must be a number in [" << lo << ", " << hi << "], got '" << input << "'";
          return os.str();
        }
        return {};
      },
      "");
}

void check_file_name(const std::string& name, const std::string& what) {
  const auto control_or_separator = [](char c) {
    return c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
  };
  if (name.empty() || name.size() > 200 || name.front() == '.' ||
      std::any_of(name.begin(), name.end(), control_or_separator))
    throw UsageError(kBadInput, what + ": '" + name +
                                    "' is not a file name: 1 to 200 characters, no '/' or '\\', no control "
                                    "characters, not starting with '.'");
}

}  // namespace siftservo::cli
