// siftservo: the command line. Each subcommand lives in its own file and parses its own flags
// with the shared CLI11 setup of cli.hpp; this file dispatches, prints the command list, the
// version and `siftservo help CMD`, and suggests a command for a misspelled one.
#include "siftservo/cli/cli.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#if SIFTSERVO_HAVE_SIM
#include "siftservo/sim/frame_io.hpp"
#endif

#include <algorithm>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

namespace siftservo::app {
int run_synth_command(int argc, char** argv);
int run_servo_command(int argc, char** argv);
int run_teach_image_command(int argc, char** argv);
#ifdef SIFTSERVO_HAVE_SIM
int run_render_command(int argc, char** argv);
#endif
#ifdef SIFTSERVO_HAVE_GRASP
int run_run_command(int argc, char** argv);
int run_teach_command(int argc, char** argv);
#endif
}  // namespace siftservo::app

namespace {

struct Command {
  const char* name;
  const char* description;
  int (*run)(int, char**);
};

const std::vector<Command>& commands() {
  static const std::vector<Command> list{
      {"synth", "servo on the synthetic planar scene (no rendering)", siftservo::app::run_synth_command},
      {"servo", "servo on your own frames (images, a video or a camera) against a taught model",
       siftservo::app::run_servo_command},
#ifdef SIFTSERVO_HAVE_SIM
      {"render", "render views of a scene or scenario file", siftservo::app::run_render_command},
#endif
#ifdef SIFTSERVO_HAVE_GRASP
      {"teach", "teach the targets of a scenario (reference models)", siftservo::app::run_teach_command},
      {"run", "run a grasp scenario: teach, servo, grasp, lift", siftservo::app::run_run_command},
#endif
  };
  return list;
}

std::string usage() {
  CLI::App root("siftservo: visual servoing with moments of SIFT features, in a simulator", "siftservo");
  siftservo::cli::configure(root, "siftservo", siftservo::cli::exit_status_text(true, true));
  for (const Command& c : commands()) root.add_subcommand(c.name, c.description);
  root.add_subcommand("help", "'siftservo help CMD': the options of CMD");
  return root.help();
}

int unknown_command(const std::string& word) {
  std::vector<std::string> names{"help"};
  for (const Command& c : commands()) names.emplace_back(c.name);
  const auto guess = siftservo::cli::closest(word, names);
  std::cerr << "siftservo: unknown command '" << word << "'" << (guess ? "; did you mean '" + *guess + "'?" : "")
            << "\n(commands:";
  for (const std::string& n : names) std::cerr << ' ' << n;
  std::cerr << "; see 'siftservo --help')\n";
  return siftservo::cli::kBadInput;
}

const Command* find(const std::string& name) {
  for (const Command& c : commands())
    if (name == c.name) return &c;
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  siftservo::servo::keep_sift_memory();
  if (argc < 2) {
    std::cerr << usage();
    return siftservo::cli::kBadInput;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h") {
    std::cout << usage();
    return 0;
  }
  if (command == "--version") {
    std::cout << siftservo::cli::version_text("siftservo") << "\n";
    return 0;
  }
  if (command == "help") {
    if (argc < 3) {
      std::cout << usage();
      return 0;
    }
    const Command* c = find(argv[2]);
    if (c == nullptr) return unknown_command(argv[2]);
    std::string name = std::string("siftservo ") + c->name;
    std::string help = "--help";
    char* args[] = {name.data(), help.data(), nullptr};
    return c->run(2, args);
  }
  const Command* c = find(command);
  // `teach --image REF.png ...` teaches from photographs (no scenario, no simulator).
  static const Command teach_image{"teach", "teach a model from photographs", siftservo::app::run_teach_image_command};
  if (command == "teach" &&
      std::any_of(argv + 2, argv + argc, [](const char* a) { return std::string_view(a).rfind("--image", 0) == 0; }))
    c = &teach_image;
  if (c == nullptr) return unknown_command(command);
  // The command sees "siftservo CMD" as its name (for its messages and its help).
  std::string name = "siftservo " + command;
  argv[1] = name.data();
  try {
    return c->run(argc - 1, argv + 1);
  } catch (const siftservo::cli::UsageError& e) {
    return siftservo::cli::report(name, e);
#if SIFTSERVO_HAVE_SIM
  } catch (const siftservo::sim::WriteError& e) {  // an output that could not be written (a video)
    std::cerr << name << ": " << e.what() << "\n";
    return siftservo::cli::kOutputError;
#endif
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return siftservo::cli::kBadInput;
  }
}
