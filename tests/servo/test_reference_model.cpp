// Tests of ReferenceModel save/load: a bit-exact round trip and diagnostics for broken files.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

#include "siftservo/servo/reference_model.hpp"

namespace siftservo::servo::test {

cv::Mat random_descriptors(int n, cv::RNG& rng);  // test_matcher.cpp

namespace {

namespace fs = std::filesystem;

// A model with awkward values: non-terminating decimals, tiny and huge magnitudes, negatives.
ReferenceModel make_model(int n) {
  cv::RNG rng(42);
  ReferenceModel model;
  // Square pixels (the moments have one focal length; the reader refuses fx != fy).
  model.intrinsics = Intrinsics{301.123456789012345, 301.123456789012345, 160.5 + 1e-13, 119.0 / 7.0, 320, 240};
  model.z_ref = 0.13 + 1.0 / 3.0 * 1e-9;
  model.features.descriptors = random_descriptors(n, rng) * 512.0F / 3.0F;
  for (int i = 0; i < n; ++i) {
    Keypoint kp;
    kp.u = rng.uniform(-160.0, 160.0) / 3.0;
    kp.v = -rng.uniform(-120.0, 120.0) * std::numbers::pi;
    kp.phi = rng.uniform(-std::numbers::pi, std::numbers::pi);
    kp.sigma = std::exp(rng.uniform(-2.0, 3.0));
    kp.response = static_cast<float>(rng.uniform(0.0, 0.1)) / 7.0F;
    kp.octave = (i * 65536 + 255) * (i % 2 == 0 ? 1 : -1);
    model.features.keypoints.push_back(kp);
    model.stats.push_back(FeatureStats{3 * i + 1, 8, 6 + i % 3});
  }
  model.features.keypoints.front().u = std::numeric_limits<double>::denorm_min();
  model.features.keypoints.back().v = -999999.0 - 1.0 / 3.0;  // near the reader's bound of 10^6 px
  model.features.descriptors.at<float>(0, 0) = std::numeric_limits<float>::min();
  model.report.candidates = 120;
  model.report.after_ambiguity = 26;
  model.report.after_verification = n;
  for (int k = 0; k < 3; ++k) {
    model.report.views.push_back(ViewReport{20 + k, k, 2 * k, 20 - 2 * k, 0.1 * k - 1.0 / 3.0});
  }
  return model;
}

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("siftservo_test_" + std::to_string(::getpid()) + "_" + name);
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_all(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
}

// Loads `path` and returns the ModelFileError message ("" when nothing was thrown).
std::string load_error(const fs::path& path) {
  try {
    (void)ReferenceModel::load(path);
  } catch (const ModelFileError& error) {
    return error.what();
  }
  return "";
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(ReferenceModel, SaveLoadRoundTripIsBitExact) {
  const ReferenceModel model = make_model(16);
  const fs::path path = temp_file("roundtrip.txt");
  model.save(path);
  const ReferenceModel loaded = ReferenceModel::load(path);

  EXPECT_TRUE(same_bits(loaded.intrinsics.fx, model.intrinsics.fx));
  EXPECT_TRUE(same_bits(loaded.intrinsics.fy, model.intrinsics.fy));
  EXPECT_TRUE(same_bits(loaded.intrinsics.cx, model.intrinsics.cx));
  EXPECT_TRUE(same_bits(loaded.intrinsics.cy, model.intrinsics.cy));
  EXPECT_EQ(loaded.intrinsics.width, 320);
  EXPECT_EQ(loaded.intrinsics.height, 240);
  EXPECT_TRUE(same_bits(loaded.z_ref, model.z_ref));
  EXPECT_EQ(loaded.report.candidates, 120);
  EXPECT_EQ(loaded.report.after_ambiguity, 26);
  EXPECT_EQ(loaded.report.after_verification, 16);
  ASSERT_EQ(loaded.report.views.size(), 3U);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(loaded.report.views[k].matched, model.report.views[k].matched);
    EXPECT_EQ(loaded.report.views[k].rejected_orientation, model.report.views[k].rejected_orientation);
    EXPECT_EQ(loaded.report.views[k].rejected_epipolar, model.report.views[k].rejected_epipolar);
    EXPECT_EQ(loaded.report.views[k].passed, model.report.views[k].passed);
    EXPECT_TRUE(same_bits(loaded.report.views[k].rotation, model.report.views[k].rotation));
  }
  ASSERT_EQ(loaded.features.size(), 16U);
  ASSERT_EQ(loaded.stats.size(), 16U);
  for (std::size_t i = 0; i < 16; ++i) {
    const Keypoint& a = model.features.keypoints[i];
    const Keypoint& b = loaded.features.keypoints[i];
    EXPECT_TRUE(same_bits(a.u, b.u)) << i;
    EXPECT_TRUE(same_bits(a.v, b.v)) << i;
    EXPECT_TRUE(same_bits(a.phi, b.phi)) << i;
    EXPECT_TRUE(same_bits(a.sigma, b.sigma)) << i;
    EXPECT_EQ(std::memcmp(&a.response, &b.response, sizeof(float)), 0) << i;
    EXPECT_EQ(a.octave, b.octave);
    EXPECT_EQ(loaded.stats[i].candidate_index, model.stats[i].candidate_index);
    EXPECT_EQ(loaded.stats[i].views_matched, model.stats[i].views_matched);
    EXPECT_EQ(loaded.stats[i].views_passed, model.stats[i].views_passed);
  }
  ASSERT_EQ(loaded.features.descriptors.type(), CV_32F);
  ASSERT_EQ(loaded.features.descriptors.size(), model.features.descriptors.size());
  EXPECT_EQ(std::memcmp(loaded.features.descriptors.data, model.features.descriptors.data, 16 * 128 * sizeof(float)),
            0);
  // Saving the loaded model reproduces the file byte for byte.
  const fs::path again = temp_file("roundtrip2.txt");
  loaded.save(again);
  EXPECT_EQ(read_all(path), read_all(again));
  EXPECT_EQ(read_all(path).rfind("siftservo-reference-model 3\n", 0), 0U);
  fs::remove(path);
  fs::remove(again);
}

TEST(ReferenceModel, FacePlaneAndReferenceViewsRoundTrip) {
  ReferenceModel model = make_model(5);
  model.plane = FacePlane{Eigen::Vector3d(0.0, std::sin(0.2), std::cos(0.2)), 0.14};
  cv::RNG rng(7);
  for (int v = 0; v < 2; ++v) {
    ReferenceView view;
    view.X_RV.linear() = Eigen::AngleAxisd(0.3 + v, Eigen::Vector3d(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
    view.X_RV.translation() = Eigen::Vector3d(0.01 * v, -0.02, 1.0 / 3.0);
    const int n = 3 + v;
    view.features.descriptors = random_descriptors(n, rng);
    for (int i = 0; i < n; ++i)
      view.features.keypoints.push_back(Keypoint{1.0 / (i + 1), -2.5 * i, 0.1 * i, 1.5, 0.01F, i});
    model.views.push_back(view);
  }
  model.views.push_back(ReferenceView{});  // a view with no features is kept
  const fs::path path = temp_file("views.txt");
  model.save(path);
  const ReferenceModel loaded = ReferenceModel::load(path);
  EXPECT_TRUE(same_bits(loaded.plane.distance, 0.14));
  EXPECT_TRUE(same_bits(loaded.plane.normal.y(), std::sin(0.2)));
  ASSERT_EQ(loaded.views.size(), 3U);
  for (std::size_t v = 0; v < 2; ++v) {
    EXPECT_EQ(loaded.views[v].X_RV.matrix(), model.views[v].X_RV.matrix());
    ASSERT_EQ(loaded.views[v].features.size(), model.views[v].features.size());
    EXPECT_EQ(cv::norm(loaded.views[v].features.descriptors, model.views[v].features.descriptors, cv::NORM_INF), 0.0);
    EXPECT_TRUE(same_bits(loaded.views[v].features.keypoints.back().v, model.views[v].features.keypoints.back().v));
  }
  EXPECT_EQ(loaded.views[2].features.size(), 0U);
  const fs::path again = temp_file("views2.txt");
  loaded.save(again);
  EXPECT_EQ(read_all(path), read_all(again));
  // A broken view line names its line.
  std::string text = read_all(path);
  const std::size_t at = text.find("\nrefview ") + 1;
  text.replace(at, text.find('\n', at) - at, "refview 1 0 0 0 1 0 0 0 2 0 0 0 3");
  write_all(path, text);
  EXPECT_NE(load_error(path).find("not a rotation matrix"), std::string::npos) << load_error(path);
  fs::remove(path);
  fs::remove(again);
}

// Format 4: a model tracked by its edges carries its mesh and virtual points, bit exact; a model
// without one is still written in format 3 (the bytes older builds read).
TEST(ReferenceModel, AnEdgeModelRoundTripsInFormatFourOthersStayFormatThree) {
  ReferenceModel model = make_model(4);
  const fs::path plain = temp_file("plain.txt");
  model.save(plain);
  EXPECT_EQ(read_all(plain).rfind("siftservo-reference-model 3\n", 0), 0U);
  EdgeModel e;
  e.vertices = {{-0.03, -0.02, 0.3}, {0.03, -0.02, 0.3 + 1.0 / 3.0 * 1e-3}, {0.03, 0.02, 0.3}, {-0.03, 0.02, 0.31}};
  e.triangles = {{0, 1, 2}, {0, 2, 3}};
  for (int i = 0; i < 4; ++i) {
    e.points.emplace_back(0.01 * i, -0.01 / 3.0, 0.3);
    e.directions.push_back(Eigen::Vector3d(1.0, 0.1 * i, 0.0).normalized());
  }
  e.sigma = 3.0 + 1e-13;
  model.edges = e;
  const fs::path path = temp_file("edges.txt");
  model.save(path);
  EXPECT_EQ(read_all(path).rfind("siftservo-reference-model 4\n", 0), 0U);
  const ReferenceModel loaded = ReferenceModel::load(path);
  ASSERT_TRUE(loaded.edges);
  EXPECT_EQ(loaded.edges->triangles, e.triangles);
  ASSERT_EQ(loaded.edges->vertices.size(), 4U);
  EXPECT_TRUE(same_bits(loaded.edges->vertices[1].z(), e.vertices[1].z()));
  EXPECT_TRUE(same_bits(loaded.edges->directions[3].y(), e.directions[3].y()));
  EXPECT_TRUE(same_bits(loaded.edges->sigma, e.sigma));
  const fs::path again = temp_file("edges2.txt");
  loaded.save(again);
  EXPECT_EQ(read_all(path), read_all(again));
  // A triangle naming a vertex that is not there names its problem.
  std::string text = read_all(path);
  const std::size_t at = text.find("\ntriangle ") + 1;
  text.replace(at, text.find('\n', at) - at, "triangle 0 1 7");
  write_all(path, text);
  EXPECT_NE(load_error(path).find("vertex index is out of range"), std::string::npos) << load_error(path);
  // As many virtual points as features.
  model.edges->points.pop_back();
  model.edges->directions.pop_back();
  model.save(path);
  EXPECT_NE(load_error(path).find("3 virtual points for 4 features"), std::string::npos) << load_error(path);
  for (const fs::path& p : {plain, path, again}) fs::remove(p);
  // The fuzzer's format-4 seed is a valid file.
  const ReferenceModel seed = ReferenceModel::load(fs::path(SIFTSERVO_SOURCE_DIR) / "fuzz" / "corpus" /
                                                   "reference_model" / "three_features_edges.model");
  ASSERT_TRUE(seed.edges);
  EXPECT_EQ(seed.edges->triangles.size(), 2U);
}

TEST(ReferenceModel, FormatOneFilesStillLoad) {
  // A file written by the earlier format (no plane line, no reference views): the face is the
  // fronto-parallel plane at z_ref and there are no additional views.
  const fs::path path = temp_file("v1.txt");
  write_all(path,
            "siftservo-reference-model 1\n"
            "intrinsics 300 300 160 120 320 240\n"
            "z_ref 0.13\n"
            "report 10 5 0 0\n"
            "features 0 128\n"
            "end\n");
  const ReferenceModel loaded = ReferenceModel::load(path);
  EXPECT_EQ(loaded.z_ref, 0.13);
  EXPECT_EQ(loaded.plane.distance, 0.13);
  EXPECT_EQ(loaded.plane.normal, Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(loaded.views.empty());
  fs::remove(path);
}

// Format 3 carries the SIFT settings teaching chose; format 2 files (without them) still load.
TEST(ReferenceModel, SiftSettingsRoundTripAndFormatTwoStillLoads) {
  ReferenceModel model;
  model.z_ref = 0.13;
  model.sift = SiftSettings{0.0137, 9.0, 1.5, 4};
  const fs::path path = temp_file("sift.txt");
  model.save(path);
  const ReferenceModel loaded = ReferenceModel::load(path);
  ASSERT_TRUE(loaded.sift.has_value());
  EXPECT_EQ(loaded.sift->contrast_threshold, 0.0137);
  EXPECT_EQ(loaded.sift->edge_threshold, 9.0);
  EXPECT_EQ(loaded.sift->sigma, 1.5);
  EXPECT_EQ(loaded.sift->n_octave_layers, 4);
  EXPECT_EQ(loaded.sift->first_octave, -1);
  // The default first octave keeps the record's bytes (older builds read it); 0 is a 6th value.
  EXPECT_NE(read_all(path).find("sift 1 0.0137 9 1.5 4\n"), std::string::npos) << read_all(path);
  model.sift->first_octave = 0;
  model.save(path);
  EXPECT_NE(read_all(path).find("sift 1 0.0137 9 1.5 4 0\n"), std::string::npos) << read_all(path);
  EXPECT_EQ(ReferenceModel::load(path).sift->first_octave, 0);
  {
    std::string bad = read_all(path);
    bad.replace(bad.find("sift 1 0.0137 9 1.5 4 0"), 23, "sift 1 0.0137 9 1.5 4 1");
    write_all(path, bad);
    EXPECT_NE(load_error(path).find("the first octave must be -1 or 0"), std::string::npos) << load_error(path);
  }
  model.sift.reset();
  model.save(path);
  EXPECT_FALSE(ReferenceModel::load(path).sift.has_value());
  // A bad value is refused with its line.
  std::string text = read_all(path);
  const auto at = text.find("sift 0 ");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, text.find('\n', at) - at, "sift 1 0 10 1.6 3");
  write_all(path, text);
  EXPECT_NE(load_error(path).find("contrast threshold must be in (0, 1)"), std::string::npos) << load_error(path);
  write_all(path,
            "siftservo-reference-model 2\n"
            "intrinsics 300 300 160 120 320 240\n"
            "z_ref 0.13\n"
            "plane 0 0 1 0.13\n"
            "report 10 5 0 0\n"
            "features 0 128\n"
            "refviews 0\n"
            "end\n");
  const ReferenceModel two = ReferenceModel::load(path);
  EXPECT_FALSE(two.sift.has_value());
  EXPECT_EQ(two.plane.distance, 0.13);
  fs::remove(path);
}

TEST(ReferenceModel, EmptyModelRoundTrips) {
  ReferenceModel model;
  model.z_ref = 0.2;
  const fs::path path = temp_file("empty.txt");
  model.save(path);
  const ReferenceModel loaded = ReferenceModel::load(path);
  EXPECT_EQ(loaded.features.size(), 0U);
  EXPECT_EQ(loaded.z_ref, 0.2);
  fs::remove(path);
}

TEST(ReferenceModel, BrokenFilesThrowNamingFileLineAndProblem) {
  const fs::path good = temp_file("good.txt");
  make_model(4).save(good);
  const std::string text = read_all(good);
  const fs::path bad = temp_file("bad.txt");
  const std::string name = bad.string();

  // Missing file.
  fs::remove(bad);
  std::string message = load_error(bad);
  EXPECT_NE(message.find(name), std::string::npos) << message;
  EXPECT_NE(message.find("cannot open"), std::string::npos) << message;

  // Wrong header and wrong version (line 1).
  write_all(bad, "something-else 1\n" + text.substr(text.find('\n') + 1));
  message = load_error(bad);
  EXPECT_NE(message.find(name + ":1:"), std::string::npos) << message;
  EXPECT_NE(message.find("header"), std::string::npos) << message;
  std::string versioned = text;
  versioned.replace(0, versioned.find('\n'), "siftservo-reference-model 5");
  write_all(bad, versioned);
  message = load_error(bad);
  EXPECT_NE(message.find(name + ":1:"), std::string::npos) << message;
  EXPECT_NE(message.find("version 5"), std::string::npos) << message;
  EXPECT_NE(message.find("teach the model again"), std::string::npos) << message;

  // Empty file.
  write_all(bad, "");
  EXPECT_NE(load_error(bad).find("empty"), std::string::npos);

  // Truncated: cut in the middle of the second feature line, and cut at a line boundary.
  std::size_t second_feature = text.find("\nfeature ", text.find("\nfeature ") + 1) + 1;
  const std::size_t feature_line = static_cast<std::size_t>(
      std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(second_feature), '\n') + 1);
  write_all(bad, text.substr(0, second_feature + 200));
  message = load_error(bad);
  EXPECT_NE(message.find(name + ":" + std::to_string(feature_line) + ":"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  write_all(bad, text.substr(0, text.rfind("end\n")));
  message = load_error(bad);
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
  EXPECT_NE(message.find("'end'"), std::string::npos) << message;

  // NaN in z_ref (line 4: header, comment, intrinsics, z_ref).
  std::string with_nan = text;
  const std::size_t z = with_nan.find("\nz_ref ") + 1;
  with_nan.replace(z, with_nan.find('\n', z) - z, "z_ref nan");
  write_all(bad, with_nan);
  message = load_error(bad);
  EXPECT_NE(message.find(name + ":4:"), std::string::npos) << message;
  EXPECT_NE(message.find("NaN"), std::string::npos) << message;

  // NaN inside a descriptor.
  std::string nan_descriptor = text;
  const std::size_t line_end = nan_descriptor.find('\n', second_feature);
  const std::size_t last_value = nan_descriptor.rfind(' ', line_end) + 1;
  nan_descriptor.replace(last_value, line_end - last_value, "-nan");
  write_all(bad, nan_descriptor);
  message = load_error(bad);
  EXPECT_NE(message.find(name + ":" + std::to_string(feature_line) + ":"), std::string::npos) << message;
  EXPECT_NE(message.find("NaN"), std::string::npos) << message;

  // Wrong descriptor length: header field and one short feature line.
  std::string length = text;
  length.replace(length.find(" 128\n"), 5, " 64\n");
  write_all(bad, length);
  EXPECT_NE(load_error(bad).find("descriptor length 64"), std::string::npos);
  std::string short_line = text;
  short_line.erase(
      short_line.rfind(' ', short_line.find('\n', second_feature)),
      short_line.find('\n', second_feature) - short_line.rfind(' ', short_line.find('\n', second_feature)));
  write_all(bad, short_line);
  message = load_error(bad);
  EXPECT_NE(message.find("descriptor length 127"), std::string::npos) << message;
  EXPECT_NE(message.find(name + ":" + std::to_string(feature_line) + ":"), std::string::npos) << message;

  // A declared count far beyond what the file can hold is refused before anything is allocated
  // (it used to allocate a 1 TB matrix for 2147483647 features).
  std::string huge = text;
  huge.replace(huge.find("features 4 128"), 14, "features 2147483647 128");
  write_all(bad, huge);
  message = load_error(bad);
  EXPECT_NE(message.find("declares 2147483647 features"), std::string::npos) << message;
  EXPECT_NE(message.find(name + ":"), std::string::npos) << message;

  // Garbage after the end.
  write_all(bad, text + "feature 1 2 3\n");
  EXPECT_NE(load_error(bad).find("after 'end'"), std::string::npos);

  // The good file still loads.
  EXPECT_EQ(load_error(good), "");
  fs::remove(good);
  fs::remove(bad);
}

TEST(ReferenceModel, SavingAnInconsistentModelThrows) {
  ReferenceModel model = make_model(3);
  model.stats.pop_back();
  EXPECT_THROW(model.save(temp_file("inconsistent.txt")), ModelFileError);
  EXPECT_THROW(make_model(2).save("/nonexistent-dir/x/model.txt"), ModelFileError);
  // A failed save leaves neither a truncated model nor its temporary behind.
  const fs::path blocked = temp_file("blocked.model");
  fs::remove_all(blocked);
  fs::create_directories(blocked / "in_the_way");
  EXPECT_THROW(make_model(2).save(blocked), ModelFileError);
  EXPECT_TRUE(fs::is_directory(blocked));
  EXPECT_FALSE(fs::exists(fs::path(blocked.string() + ".partial")));
  fs::remove_all(blocked);
}

// Records with values no image can have are refused naming the file, the line and the bound
// (a sigma of 10^6 in the SIFT record allocated without end, a z_ref of 5e-324 divided).
TEST(ReferenceModel, RecordsOutsideTheirBoundsAreRefusedNamingTheLine) {
  const fs::path good = temp_file("bounds_good.txt");
  make_model(4).save(good);
  const std::string text = read_all(good);
  const fs::path bad = temp_file("bounds_bad.txt");
  // The text with the first line starting with `keyword` replaced by `line`.
  const auto with = [&](const std::string& keyword, const std::string& line) {
    std::string t = text;
    const std::size_t at = t.find("\n" + keyword + " ");
    EXPECT_NE(at, std::string::npos) << keyword;
    const std::size_t end = t.find('\n', at + 1);
    t.replace(at + 1, end - at - 1, line);
    return t;
  };
  const std::vector<std::pair<std::string, std::string>> cases{
      {with("sift", "sift 1 0.04 10 1000000 3"), "sigma in [0.1, 10] px"},
      {with("sift", "sift 1 0.04 10 1e-300 3"), "sigma in [0.1, 10] px"},
      {with("sift", "sift 1 0.04 1e300 1.6 3"), "edge threshold must be at most 1000"},
      {with("intrinsics", "intrinsics 1e308 1e308 160 120 320 240"), "focal lengths must be at most"},
      {with("intrinsics", "intrinsics 300 301 160 120 320 240"), "square pixels"},
      {with("intrinsics", "intrinsics 300 300 160 120 100000 240"), "at most 16384 px a side"},
      {with("z_ref", "z_ref 5e-324"), "z_ref must be in [0.0001, 100] m"},
  };
  for (const auto& [file, problem] : cases) {
    write_all(bad, file);
    const std::string message = load_error(bad);
    EXPECT_NE(message.find(bad.string() + ":"), std::string::npos) << message;
    EXPECT_NE(message.find(problem), std::string::npos) << message;
  }
  // A feature with sigma 0, -1 or 10^9 (the moments divide by it; NaN is refused as every field is).
  for (const std::string sigma : {"0", "-1", "1e9"}) {
    std::string t = text;
    const std::size_t at = t.find("\nfeature ");
    ASSERT_NE(at, std::string::npos);
    // feature u v phi sigma ...: the fifth token.
    std::size_t p = at + 1;
    for (int k = 0; k < 4; ++k) p = t.find(' ', p) + 1;
    t.replace(p, t.find(' ', p) - p, sigma);
    write_all(bad, t);
    const std::string message = load_error(bad);
    EXPECT_NE(message.find("sigma must be in (0, 10000] px"), std::string::npos) << sigma << ": " << message;
  }
}

// A save renames only onto a regular file or a missing name; a load reads only a regular file:
// a device, a FIFO or a link is left as it was (opening a FIFO would wait for ever).
TEST(ReferenceModel, NeverReadsOrReplacesADeviceAFifoOrALink) {
  const fs::path dir = temp_file("special");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path fifo = dir / "model.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const ReferenceModel model = make_model(4);
  const auto refused = [](const auto& call, const std::string& problem) {
    try {
      call();
      ADD_FAILURE() << "no error, expected: " << problem;
    } catch (const ModelFileError& e) {
      EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
    }
  };
  refused([&] { (void)ReferenceModel::load(fifo); }, fifo.string() + ": not a regular file");
  refused([&] { (void)ReferenceModel::load("/dev/zero"); }, "/dev/zero: not a regular file");
  refused([&] { model.save(fifo); }, fifo.string() + ": exists and is not a regular file");
  EXPECT_TRUE(fs::is_fifo(fifo));
  refused([&] { model.save("/dev/null"); }, "/dev/null: exists and is not a regular file");
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  // A link is not replaced (it could point out of the folder), nor followed.
  const fs::path target = dir / "elsewhere.model";
  std::ofstream(target) << "kept";
  const fs::path link = dir / "link.model";
  fs::create_symlink(target, link);
  refused([&] { model.save(link); }, link.string() + ": exists and is not a regular file");
  EXPECT_EQ(read_all(target), "kept");
  // A FIFO in place of the temporary name blocks nothing either.
  const fs::path real = dir / "real.model";
  ASSERT_EQ(::mkfifo((real.string() + ".partial").c_str(), 0600), 0);
  refused([&] { model.save(real); }, real.string() + ".partial: exists and is not a regular file");
  EXPECT_FALSE(fs::exists(real));
  // A regular file is replaced as before.
  const fs::path plain = dir / "plain.model";
  std::ofstream(plain) << "old";
  model.save(plain);
  EXPECT_EQ(ReferenceModel::load(plain).features.size(), 4U);
  fs::remove_all(dir);
}

}  // namespace siftservo::servo::test
