// merge_domain: one split of shard files is summarised; mixed splits and missing shards are
// refused with the files named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "experiments.hpp"

namespace siftservo::eval {
namespace {

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "eval_merge" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// One shard file with one row per (start, success) for the jacobian controller.
void write_shard(const std::filesystem::path& dir, int shard, int count,
                 const std::vector<std::pair<int, bool>>& rows) {
  std::ofstream out(dir / ("domain-shard-" + std::to_string(shard) + "-of-" + std::to_string(count) + ".csv"));
  out << "start,controller,dx_mm,dy_mm,dz_mm,da_deg,db_deg,dg_deg,success,iterations,iterations_to_tolerance,x_mm,"
         "y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,path_mm,straight_mm,min_matched,failure\n";
  for (const auto& [start, success] : rows)
    out << start << ",jacobian,1,2,3,4,5,6," << (success ? 1 : 0) << ",40,30,0.1,0.1,0.1,0.1,0.1,0.1,120,100,50,\"\"\n";
}

RunContext context(const std::filesystem::path& dir) {
  RunContext ctx;
  ctx.out = dir;
  return ctx;
}

TEST(MergeDomain, SummarisesOneSplit) {
  const auto dir = fresh_dir("one_split");
  write_shard(dir, 0, 2, {{0, true}, {2, true}});
  write_shard(dir, 1, 2, {{1, false}, {3, true}});
  const std::string md = merge_domain(context(dir));
  EXPECT_NE(md.find("4 seeded random starts"), std::string::npos) << md;
  EXPECT_NE(md.find("| jacobian | 4 | 75.0 %"), std::string::npos) << md;
}

TEST(MergeDomain, RefusesMixedSplitsUnlessOneIsNamed) {
  const auto dir = fresh_dir("mixed");
  write_shard(dir, 0, 2, {{0, true}});
  write_shard(dir, 1, 2, {{1, true}});
  write_shard(dir, 0, 1, {{0, false}, {1, false}});  // a stale unsharded run
  try {
    (void)merge_domain(context(dir));
    ADD_FAILURE() << "mixed splits accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("different splits"), std::string::npos) << what;
    EXPECT_NE(what.find("domain-shard-0-of-1.csv"), std::string::npos) << what;
  }
  // An unsharded run reads only its own file.
  EXPECT_NE(merge_domain(context(dir), 1).find("| jacobian | 2 | 0.0 %"), std::string::npos);
  EXPECT_NE(merge_domain(context(dir), 2).find("| jacobian | 2 | 100.0 %"), std::string::npos);
}

TEST(MergeDomain, RefusesAMissingShardOrNoFiles) {
  const auto dir = fresh_dir("missing");
  EXPECT_THROW((void)merge_domain(context(dir)), std::runtime_error);
  write_shard(dir, 0, 3, {{0, true}});
  write_shard(dir, 2, 3, {{2, true}});
  try {
    (void)merge_domain(context(dir));
    ADD_FAILURE() << "missing shard accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lacks domain-shard-1-of-3.csv"), std::string::npos) << e.what();
  }
}

TEST(MergeHemisphere, SummarisesShardsByControllerTiltBandAndFailureClass) {
  const auto dir = fresh_dir("hemisphere");
  auto shard = [&dir](int i, const std::string& rows) {
    std::ofstream out(dir / ("hemisphere-shard-" + std::to_string(i) + "-of-2.csv"));
    out << "start,controller,dx_mm,dy_mm,dz_mm,da_deg,db_deg,dg_deg,success,iterations,iterations_to_tolerance,x_mm,"
           "y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,path_mm,straight_mm,min_matched,failure,failure_class,start_matched,"
           "tilt_deg,azimuth_deg,roll_deg,distance\n"
        << rows;
  };
  shard(0,
        "0,staged,0,0,0,0,0,0,1,30,20,0.1,0,0,0,0,0,110,100,40,\"\",,40,10,0,0,1.2\n"
        "0,point,0,0,0,0,0,0,0,150,-1,9,0,0,0,0,0,500,100,0,\"x\",lost from view,40,10,0,0,1.2\n");
  shard(1,
        "1,staged,0,0,0,0,0,0,1,40,30,0.1,0,0,0,0,0,120,100,40,\"\",,0,60,0,0,2.0\n"
        "1,point,0,0,0,0,0,0,0,30,-1,9,0,0,0,0,0,0,100,0,\"x\",not found,0,60,0,0,2.0\n");
  const std::string md = merge_hemisphere(context(dir));
  EXPECT_NE(md.find("2 seeded starts"), std::string::npos) << md;
  EXPECT_NE(md.find("| staged | 2 | 100.0 % | 1 / 1 | 1 / 1 | 25 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| point | 2 | 0.0 % | 0 / 1 | 0 / 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 1 / 0 / 1 / 0 / 0 / 0 |"), std::string::npos) << md;  // lost from view, not found
  EXPECT_NE(md.find("| staged | 1 / 1 | 0 / 0 | 0 / 0 | 1 / 1 |"), std::string::npos) << md;  // tilt bands
}

}  // namespace
}  // namespace siftservo::eval
