#include "siftservo/sim/data_dirs.hpp"

#include <dlfcn.h>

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
  if (!search.module.empty()) {
    std::filesystem::path prefix = search.module.parent_path();
    for (int k = 0; k < 5 && !prefix.empty() && prefix != prefix.root_path(); ++k, prefix = prefix.parent_path())
      out.push_back(prefix / "share" / "siftservo" / search.subfolder);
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
  if (const auto m = this_module(); m != search.executable) search.module = m;
  search.installed = SIFTSERVO_INSTALL_ASSET_DIR;
  search.build = SIFTSERVO_DEFAULT_ASSET_DIR;
  return find_data_dir(search);
}

std::filesystem::path this_module() {
  static const int anchor = 0;
  Dl_info info{};
  if (dladdr(&anchor, &info) == 0 || info.dli_fname == nullptr || *info.dli_fname == '\0') return {};
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(info.dli_fname, ec);
  return ec ? std::filesystem::path(info.dli_fname) : p;
}

}  // namespace siftservo::sim
