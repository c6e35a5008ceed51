// siftservo: the command line. Each subcommand lives in its own file.
#include <cstring>
#include <iostream>
#include <string>

namespace siftservo::app {
int run_synth_command(int argc, char** argv);
#ifdef SIFTSERVO_HAVE_SIM
int run_render_command(int argc, char** argv);
#endif
#ifdef SIFTSERVO_HAVE_GRASP
int run_run_command(int argc, char** argv);
int run_teach_command(int argc, char** argv);
#endif
}  // namespace siftservo::app

namespace {
void usage(std::ostream& out) {
  out << "usage: siftservo <command> [options]\n"
         "commands:\n"
         "  synth    servo on the synthetic planar scene (no rendering); see 'siftservo synth --help'\n"
#ifdef SIFTSERVO_HAVE_SIM
         "  render   render one view of a scene file; see 'siftservo render --help'\n"
#endif
#ifdef SIFTSERVO_HAVE_GRASP
         "  teach    teach the targets of a scenario (reference models); see 'siftservo teach --help'\n"
         "  run      run a grasp scenario: teach, servo, grasp, lift; see 'siftservo run --help'\n"
#endif
      ;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  try {
    if (command == "synth") return siftservo::app::run_synth_command(argc - 1, argv + 1);
#ifdef SIFTSERVO_HAVE_SIM
    if (command == "render") return siftservo::app::run_render_command(argc - 1, argv + 1);
#endif
#ifdef SIFTSERVO_HAVE_GRASP
    if (command == "run") return siftservo::app::run_run_command(argc - 1, argv + 1);
    if (command == "teach") return siftservo::app::run_teach_command(argc - 1, argv + 1);
#endif
  } catch (const std::exception& e) {
    std::cerr << "siftservo " << command << ": " << e.what() << "\n";
    return 2;
  }
  std::cerr << "siftservo: unknown command '" << command << "'\n";
  usage(std::cerr);
  return 2;
}
