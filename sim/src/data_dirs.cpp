#include "siftservo/sim/data_dirs.hpp"

#include <cstdlib>
#include <system_error>

namespace siftservo::sim {

std::vector<std::filesystem::path> data_dir_candidates(const DataDirSearch& search) {
  if (!search.environment.empty()) return {search.environment};
  std::vector<std::filesystem::path> out;
  if (!search.executable.empty()) {
    // PREFIX/bin/siftservo -> PREFIX/share/siftservo/SUBFOLDER
    out.push_back(search.executable.parent_path().parent_path() / "share" / "siftservo" / search.subfolder);
  }
  if (!search.installed.empty()) out.push_back(search.installed);
  if (!search.build.empty()) out.push_back(search.build);
  return out;
}

std::filesystem::path find_data_dir(const DataDirSearch& search) {
  if (!search.environment.empty()) return search.environment;
  std::error_code ec;
  for (const auto& dir : data_dir_candidates(search))
    if (std::filesystem::is_regular_file(dir / search.marker, ec)) return dir;
  return search.build;
}

std::filesystem::path default_asset_dir() {
  DataDirSearch search;
  if (const char* env = std::getenv("SIFTSERVO_ASSET_DIR"); env != nullptr) search.environment = env;
  std::error_code ec;
  search.executable = std::filesystem::read_symlink("/proc/self/exe", ec);
  search.installed = SIFTSERVO_INSTALL_ASSET_DIR;
  search.build = SIFTSERVO_DEFAULT_ASSET_DIR;
  return find_data_dir(search);
}

}  // namespace siftservo::sim
