// What the guarded mesh import costs: load_model of each file in a child process (the default)
// against the same import in this process, the median of N loads each; optionally with a large
// resident parent (--ballast MiB, touched) whose page tables the fork copies, and with the EGL
// renderer's threads running (--egl), as in `siftservo run`.
//
// Usage: siftservo_import_bench [FILE ...] [--loads N] [--ballast MiB] [--egl]
//        (default files: the generated assets)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "siftservo/sim/data_dirs.hpp"
#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/renderer.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using siftservo::sim::ImportMode;
using siftservo::sim::LoadOptions;

double median_ms(const std::filesystem::path& file, ImportMode mode, int loads) {
  LoadOptions options;
  options.import_mode = mode;
  std::vector<double> ms;
  for (int i = 0; i < loads; ++i) {
    const auto start = Clock::now();
    (void)siftservo::sim::load_model(file, options);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  int loads = 15;
  std::size_t ballast_mib = 0;
  bool egl = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--loads" && i + 1 < argc)
      loads = std::max(1, std::atoi(argv[++i]));
    else if (a == "--ballast" && i + 1 < argc)
      ballast_mib = static_cast<std::size_t>(std::atoll(argv[++i]));
    else if (a == "--egl")
      egl = true;
    else
      files.emplace_back(a);
  }
  if (files.empty()) {
    for (const auto& e : std::filesystem::directory_iterator(siftservo::sim::default_asset_dir()))
      if (e.path().extension() == ".obj") files.push_back(e.path());
    std::sort(files.begin(), files.end());
  }
  std::vector<char> ballast(ballast_mib << 20);
  for (std::size_t i = 0; i < ballast.size(); i += 4096) ballast[i] = static_cast<char>(i);
  std::unique_ptr<siftservo::sim::EglRenderer> renderer;
  if (egl) renderer = std::make_unique<siftservo::sim::EglRenderer>();
  std::printf("median of %d loads per file; parent ballast %zu MiB%s\n", loads, ballast_mib,
              egl ? ", EGL renderer running" : "");
  std::printf("%-28s %9s %12s %10s %12s\n", "file", "vertices", "in-process", "guarded", "guard cost");
  double sum_in = 0, sum_guarded = 0;
  for (const auto& file : files) {
    const auto model = siftservo::sim::load_model(file);
    std::size_t vertices = 0;
    for (const auto& m : model->meshes) vertices += m.vertex_count();
    const double in = median_ms(file, ImportMode::kInProcess, loads);
    const double guarded = median_ms(file, ImportMode::kGuarded, loads);
    sum_in += in;
    sum_guarded += guarded;
    std::printf("%-28s %9zu %9.2f ms %7.2f ms %9.2f ms\n", file.filename().string().c_str(), vertices, in, guarded,
                guarded - in);
  }
  std::printf("%-28s %9s %9.2f ms %7.2f ms %9.2f ms (mean cost %.2f ms per file)\n", "all", "", sum_in, sum_guarded,
              sum_guarded - sum_in, (sum_guarded - sum_in) / static_cast<double>(files.size()));
  return ballast.empty() || ballast[0] == 0 ? 0 : 1;
}
