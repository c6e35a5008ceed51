// The command line of every command (CLI11): --help with defaults and exit statuses,
// --version, `help CMD`, "did you mean" for misspelled commands and flags, renamed flags,
// --opt=value, and the paths checked before any work. Only the real binary is run; none of
// these tests renders a frame.
#include <cctype>
#include <nlohmann/json.hpp>
#include <tuple>

#include "command.hpp"

namespace siftservo::test {
namespace {

// "siftservo MAJOR.MINOR.PATCH (git REVISION)\n" (checked by hand: std::regex's std::function
// members give GCC's sanitizer builds a false maybe-uninitialized warning).
bool is_version_line(const std::string& s) {
  const std::string head = "siftservo ";
  if (s.rfind(head, 0) != 0) return false;
  std::size_t i = head.size();
  for (int part = 0; part < 3; ++part) {
    const std::size_t digits = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])) != 0) ++i;
    if (i == digits) return false;
    if (part < 2 && (i >= s.size() || s[i++] != '.')) return false;
  }
  const std::string git = " (git ";
  if (s.compare(i, git.size(), git) != 0) return false;
  i += git.size();
  const std::size_t close = s.find(')', i);
  return close != std::string::npos && close > i && s.substr(close) == ")\n";
}

TEST(Cli, VersionNamesTheToolAndTheRevision) {
  for (const char* args : {"--version", "run --version", "render --version", "synth --version"}) {
    const auto [status, output] = siftservo(args);
    EXPECT_EQ(status, 0) << args << ": " << output;
    EXPECT_TRUE(is_version_line(output)) << output;
  }
}

TEST(Cli, HelpListsTheCommandsAndEveryCommandHasHelpWithDefaultsAndExitStatuses) {
  auto [status, output] = siftservo("--help");
  EXPECT_EQ(status, 0) << output;
  for (const char* command : {"synth", "render", "teach", "run", "help"})
    EXPECT_TRUE(contains(output, command)) << output;
  std::tie(status, output) = siftservo("help run");
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "--every K:INT in [0 - 1000000]=0")) << output;  // the default
  EXPECT_TRUE(contains(output, "Exit status: 0 ok, 1 a target failed")) << output;
  EXPECT_TRUE(contains(output, "130 interrupted")) << output;
  std::tie(status, output) = siftservo("render --help");
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "--fps FLOAT:POSITIVE=30")) << output;
  // No arguments at all: the usage on stderr and status 2.
  std::tie(status, output) = siftservo("");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "Subcommands:")) << output;
}

TEST(Cli, MisspelledCommandsAndFlagsGetASuggestion) {
  auto [status, output] = siftservo("rnu scenarios/x.yaml");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "unknown command 'rnu'; did you mean 'run'?")) << output;
  std::tie(status, output) = siftservo("help rendr");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "did you mean 'render'?")) << output;
  const std::string scenario = source("scenarios/paper_experiment.yaml").string();
  const auto out = output_dir("never");
  std::tie(status, output) = siftservo("run " + scenario + " --out " + out.string() + " --contoller staged");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "unknown option '--contoller'; did you mean '--controller'?")) << output;
  std::tie(status, output) = siftservo("synth --controler point");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "did you mean '--controller'?")) << output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Cli, RenamedFlagsSayWhatToUseInstead) {
  // run --frames K used to mean "every K-th frame" while render --frames N counts frames.
  const auto out = output_dir("renamed");
  const auto [status, output] =
      siftservo("run " + source("scenarios/paper_experiment.yaml").string() + " --out " + out.string() + " --frames 5");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "--frames: renamed to '--every K'")) << output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Cli, BadValuesAreExitTwoWithTheFlag) {
  auto [status, output] = siftservo("run " + source("scenarios/paper_experiment.yaml").string() +
                                    " --out=" + output_dir("bad_values").string() + " --controller=fast");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "--controller: fast not in {staged,jacobian,decoupled,weighted,point}")) << output;
  std::tie(status, output) =
      siftservo("run " + source("scenarios/paper_experiment.yaml").string() + " --out x --every=-1");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "--every: Value -1 not in range")) << output;
  // An optional-value flag before the scenario does not swallow it.
  std::tie(status, output) =
      siftservo("run --video " + source("scenarios/paper_experiment.yaml").string() + " --out x --controller fast");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "--controller: fast not in")) << output;
  std::tie(status, output) = siftservo("run --out x");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "scenario is required")) << output;
}

// Numbers that are not finite, negative seeds and empty list items are bad input naming the flag
// (CLI11's ranges let NaN through; "-1" wrapped into a huge seed; ",,," read as zeros).
TEST(Cli, NumbersThatAreNotFiniteOrInRangeAreExitTwoWithTheFlag) {
  const std::string scenario = source("scenarios/paper_experiment.yaml").string();
  const std::string out = output_dir("bad_numbers").string();
  const std::vector<std::pair<std::string, std::string>> cases{
      {"synth --controller decoupled --noise=nan", "--noise"},
      {"synth --controller decoupled --dropout=nan", "--dropout"},
      {"synth --controller decoupled --gain=nan", "--gain"},
      {"synth --controller decoupled --tilt=inf", "--tilt"},
      {"synth --controller decoupled --seed=-1", "--seed"},
      {"synth --tilt-sweep=,,,", "--tilt-sweep: expected a finite number, got ''"},
      {"run " + scenario + " --out " + out + " --video-fps nan", "--video-fps"},
      {"render " + scenario + " --camera observer --out " + out + "/x.png --fps 1e-300", "--fps"},
      {"render " + scenario + " --camera observer --out " + out + "/x.png --fps nan", "--fps"},
      {"servo --model " + out + "/none.model --images " + out + " --out " + out + "/s --fps=nan",
       "--fps: a finite number is needed, got 'nan'"},
  };
  for (const auto& [args, flag] : cases) {
    const auto [status, output] = siftservo(args);
    EXPECT_EQ(status, 2) << args << ": " << output;
    EXPECT_TRUE(contains(output, flag)) << args << ": " << output;
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/x.png"));
}

TEST(Cli, InputPathsAreCheckedBeforeAnyWork) {
  const auto out = output_dir("missing_input");
  auto [status, output] = siftservo("run " + (out.parent_path() / "nowhere.yaml").string() + " --out " + out.string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "scenario: " + (out.parent_path() / "nowhere.yaml").string() + ": no such file"))
      << output;
  EXPECT_FALSE(std::filesystem::exists(out));  // nothing created
  std::tie(status, output) = siftservo("teach " + out.parent_path().string() + " --out " + out.string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "is a folder, not a file")) << output;
  std::tie(status, output) =
      siftservo("render " + source("scenarios/kitchen_table.yaml").string() + " --out " + (out / "frame.xyz").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "no image format for this extension")) << output;
  std::tie(status, output) = siftservo("render " + source("scenarios/kitchen_table.yaml").string() + " --out " +
                                       (out / "f.png").string() + " --video=" + (out / "f.avi").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "--video: expected a .mp4 file name")) << output;
}

TEST(Cli, OutputFoldersAreCheckedBeforeAnyWork) {
  const std::string scenario = source("scenarios/paper_experiment.yaml").string();
  const auto out = output_dir("foreign");
  std::filesystem::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine\n";
  auto [status, output] = siftservo("run " + scenario + " --out " + out.string() + " --force");
  EXPECT_EQ(status, 3) << output;
  EXPECT_TRUE(contains(output, "holds 'notes.txt', which siftservo did not write")) << output;
  EXPECT_TRUE(std::filesystem::exists(out / "notes.txt"));  // never removed, not even with --force
  // A synth log where a folder is.
  std::tie(status, output) = siftservo("synth --controller point --quiet --log " + out.string());
  EXPECT_EQ(status, 3) << output;
  EXPECT_TRUE(contains(output, "--log: " + out.string() + ": is a folder, not a file")) << output;
}

TEST(Cli, SynthJsonIsIndentedWithTheToolVersion) {
  const auto [status, output] =
      shell(std::string(SIFTSERVO_EXE) + " synth --controller decoupled --quiet --json 2>/dev/null");
  EXPECT_EQ(status, 0) << output;
  const auto j = nlohmann::json::parse(output);
  EXPECT_TRUE(j.at("converged").get<bool>());
  EXPECT_FALSE(j.at("tool_version").get<std::string>().empty());
  EXPECT_TRUE(contains(output, "\n  \"controller\": \"decoupled\",\n")) << output;
  // Its per-iteration log names the units of every column.
  const auto log = output_dir("synth_log") / "synth.csv";
  const auto [log_status, log_output] = siftservo("synth --controller decoupled --quiet --log=" + log.string());
  EXPECT_EQ(log_status, 0) << log_output;
  const std::string text = read_text(log);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "iteration,features_used,true_task_x_mm,true_task_y_mm,true_task_z_mm,true_task_alpha_deg,"
            "true_task_beta_deg,true_task_gamma_deg,e_x_px,e_y_px,e_z_px,e_alpha_px2,e_beta_px2,e_gamma_rad,"
            "twist_x_m,twist_y_m,twist_z_m,twist_alpha_rad,twist_beta_rad,twist_gamma_rad,condition,status");
}

// A write that fails after the file opened (a full disk) is an output error naming the file and
// the OS error, not a silent success.
TEST(Cli, ASynthLogOnAFullDiskIsAnOutputError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto [status, output] = siftservo("synth --controller point --quiet --log /dev/full");
  EXPECT_EQ(status, 3) << output;
  EXPECT_TRUE(contains(output, "/dev/full: cannot write the log file: No space left on device")) << output;
}

}  // namespace
}  // namespace siftservo::test
