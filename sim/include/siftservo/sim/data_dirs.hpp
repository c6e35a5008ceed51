// Where the project's data folders (the generated assets) are found at run time, so that an
// installed or moved build finds them, not only the build tree compiled in.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace siftservo::sim {

/// The places a data folder is looked for, in order.
struct DataDirSearch {
  std::string environment;           ///< value of the environment variable ("" when unset)
  std::filesystem::path executable;  ///< the running program (its prefix's share folder is tried)
  /// The shared object holding this code (the Python module: PREFIX/lib/pythonX.Y/site-packages/
  /// siftservo/_siftservo.so): PREFIX/share/siftservo/SUBFOLDER is tried for each of its first
  /// five parent folders as PREFIX. Empty: not tried.
  std::filesystem::path module;
  std::filesystem::path installed;     ///< the install prefix's share folder, compiled in
  std::filesystem::path build;         ///< the build tree's folder, compiled in
  std::string subfolder = "assets";    ///< under PREFIX/share/siftservo/
  std::string marker = "catalog.txt";  ///< a folder counts when it holds this file
};

/// The folders tried, in order: `environment` when set (then only it: an explicit choice is
/// never overridden), PREFIX/share/siftservo/SUBFOLDER for the prefix of `executable`
/// (EXE/../share/...), the same for the parents of `module`, `installed`, `build`.
[[nodiscard]] std::vector<std::filesystem::path> data_dir_candidates(const DataDirSearch& search);

/// The first candidate that holds `marker`; the environment's value even when it does not (the
/// error then names it); else `build` (where a build would write the data).
[[nodiscard]] std::filesystem::path find_data_dir(const DataDirSearch& search);

/// The generated assets' folder: $SIFTSERVO_ASSET_DIR if set, else the installed share folder
/// (PREFIX/share/siftservo/assets, next to the running program's bin/ or the compiled-in
/// install prefix), else the build tree's assets folder.
[[nodiscard]] std::filesystem::path default_asset_dir();

/// The shared object (or program) this library is linked into, from the dynamic loader; empty
/// where it cannot say.
[[nodiscard]] std::filesystem::path this_module();

}  // namespace siftservo::sim
