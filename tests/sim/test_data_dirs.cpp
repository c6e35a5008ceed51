// The data folders found at run time: the environment variable, then the installed share folder
// (next to the program's prefix, then the compiled-in prefix), then the build tree.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "siftservo/sim/data_dirs.hpp"

namespace fs = std::filesystem;
using siftservo::sim::DataDirSearch;
using siftservo::sim::find_data_dir;

namespace {

struct Tree {
  fs::path root = fs::temp_directory_path() / ("siftservo_data_dirs_" + std::to_string(::getpid()));
  Tree() {
    fs::remove_all(root);
    fs::create_directories(root);
  }
  ~Tree() { fs::remove_all(root); }
  fs::path with_catalog(const fs::path& relative) const {
    fs::create_directories(root / relative);
    std::ofstream(root / relative / "catalog.txt") << "box\n";
    return root / relative;
  }
};

DataDirSearch search_in(const Tree& t) {
  DataDirSearch s;
  s.executable = t.root / "prefix/bin/siftservo";
  s.installed = t.root / "usr/share/siftservo/assets";
  s.build = t.root / "build/assets";
  return s;
}

}  // namespace

TEST(DataDirs, TheEnvironmentWinsEvenWhereItHoldsNothing) {
  const Tree t;
  t.with_catalog("prefix/share/siftservo/assets");
  DataDirSearch s = search_in(t);
  s.environment = (t.root / "mine").string();
  EXPECT_EQ(find_data_dir(s), t.root / "mine");
  EXPECT_EQ(siftservo::sim::data_dir_candidates(s).size(), 1U);
}

TEST(DataDirs, TheProgramsShareFolderComesBeforeTheCompiledInOnes) {
  const Tree t;
  const fs::path share = t.with_catalog("prefix/share/siftservo/assets");
  t.with_catalog("usr/share/siftservo/assets");
  t.with_catalog("build/assets");
  EXPECT_EQ(find_data_dir(search_in(t)), share);
}

TEST(DataDirs, TheInstallPrefixComesBeforeTheBuildTree) {
  const Tree t;
  const fs::path installed = t.with_catalog("usr/share/siftservo/assets");
  t.with_catalog("build/assets");
  EXPECT_EQ(find_data_dir(search_in(t)), installed);
}

TEST(DataDirs, TheBuildTreeLastAndWhereNothingIsFound) {
  const Tree t;
  // A share folder without the catalog does not count.
  fs::create_directories(t.root / "prefix/share/siftservo/assets");
  EXPECT_EQ(find_data_dir(search_in(t)), t.root / "build/assets");
  t.with_catalog("build/assets");
  EXPECT_EQ(find_data_dir(search_in(t)), t.root / "build/assets");
}

TEST(DataDirs, DefaultAssetDirFollowsTheEnvironment) {
  ASSERT_EQ(::setenv("SIFTSERVO_ASSET_DIR", "/somewhere/assets", 1), 0);
  EXPECT_EQ(siftservo::sim::default_asset_dir(), fs::path("/somewhere/assets"));
  ::unsetenv("SIFTSERVO_ASSET_DIR");
  // Unset: this test program is in the build tree, whose generated assets are found.
  EXPECT_EQ(siftservo::sim::default_asset_dir(), fs::path(SIFTSERVO_BINARY_DIR) / "assets");
}

// The Python module: PREFIX/lib/python3.11/site-packages/siftservo/_siftservo.so finds
// PREFIX/share/siftservo/assets (a parent folder of the module), after the program's prefix and
// before the compiled-in folders.
TEST(DataDirs, TheModulesPrefixIsFoundAmongItsParents) {
  const Tree t;
  const fs::path share = t.with_catalog("venv/share/siftservo/assets");
  t.with_catalog("usr/share/siftservo/assets");
  DataDirSearch s = search_in(t);
  s.module = t.root / "venv/lib/python3.11/site-packages/siftservo/_siftservo.so";
  EXPECT_EQ(find_data_dir(s), share);
  t.with_catalog("prefix/share/siftservo/assets");
  EXPECT_EQ(find_data_dir(s), t.root / "prefix/share/siftservo/assets");
  // Only the first five parents: a module deeper below the prefix does not reach it.
  s.module = t.root / "venv/a/b/c/d/e/f/_siftservo.so";
  fs::remove_all(t.root / "prefix");
  EXPECT_EQ(find_data_dir(s), t.root / "usr/share/siftservo/assets");
}

TEST(DataDirs, ThisModuleIsTheProgramThatLinksTheLibrary) {
  const fs::path m = siftservo::sim::this_module();
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m.filename(), "sim_unit_tests");
}
