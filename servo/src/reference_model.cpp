// Save and load of the reference model, format version 3 (4 with an edge model), reading 1 and 2 too
// (docs/reference-model-format.md).
#include "siftservo/servo/reference_model.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <system_error>

namespace siftservo::servo {
namespace {

constexpr std::string_view kMagic = "siftservo-reference-model";
constexpr int kDescriptorLength = 128;

// --- writing: locale-independent, 17 significant digits for doubles and 9 for floats -----------

std::string format_double(double value) {
  char buffer[64];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, 17);
  return error == std::errc() ? std::string(buffer, end) : std::string("nan");
}

std::string format_float(float value) {
  char buffer[64];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, 9);
  return error == std::errc() ? std::string(buffer, end) : std::string("nan");
}

// --- reading: one record (non-blank, non-comment line) at a time, with its line number -------

/// Bounds of a model's values that no camera or image of this project comes near: features
/// within a million pixels of the principal point and scales up to 10,000 px, focal lengths up
/// to 10^6 px, images up to 16384 px a side (as textures), z_ref from 0.1 mm to 100 m, and SIFT
/// settings that OpenCV can run without exhausting memory (sigma 0.1 to 10 px, the edge
/// threshold up to 1000).
constexpr double kMaxPosition = 1e6;
constexpr double kMaxSigma = 1e4;
constexpr double kMaxFocal = 1e6;
constexpr int kMaxImageSide = 16384;
constexpr double kMinZRef = 1e-4;
constexpr double kMaxZRef = 100.0;

/// The largest model file read [bytes]: 100,000 features with descriptors are about 130 MB.
constexpr std::uintmax_t kMaxModelFileBytes = std::uintmax_t{1} << 29;

class RecordReader {
 public:
  explicit RecordReader(const std::filesystem::path& path) : path_(path), stream_(checked(path)) {
    if (!stream_) fail_file("cannot open file for reading");
  }

  /// A regular file within the size limit, checked before it is opened (a FIFO would block the
  /// open, a device would be read for ever).
  static const std::filesystem::path& checked(const std::filesystem::path& path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status))
      throw ModelFileError(path.string() + ": cannot open file for reading: no such file");
    if (!std::filesystem::is_regular_file(status))
      throw ModelFileError(path.string() + ": not a regular file (a folder, device, FIFO or socket): not read");
    const auto bytes = std::filesystem::file_size(path, ec);
    if (!ec && bytes > kMaxModelFileBytes)
      throw ModelFileError(path.string() + ": " + std::to_string(bytes) + " bytes, more than a model may have (" +
                           std::to_string(kMaxModelFileBytes >> 20) + " MiB)");
    return path;
  }

  [[noreturn]] void fail_file(const std::string& problem) const {
    throw ModelFileError(path_.string() + ": " + problem);
  }
  [[noreturn]] void fail(const std::string& problem) const {
    throw ModelFileError(path_.string() + ":" + std::to_string(line_number_) + ": " + problem);
  }

  // Reads the next record; when `keyword` is given, checks its first token.
  const std::vector<std::string>& next(std::string_view keyword) {
    std::string line;
    while (std::getline(stream_, line)) {
      ++line_number_;
      // getline stops at the end of the file without a newline: the line was cut off.
      incomplete_line_ = stream_.eof();
      tokens_.clear();
      std::istringstream split(line);
      for (std::string token; split >> token;) tokens_.push_back(token);
      if (tokens_.empty() || tokens_.front().front() == '#') continue;
      if (!keyword.empty() && tokens_.front() != keyword) {
        fail("expected '" + std::string(keyword) + "', found '" + tokens_.front() + "'");
      }
      return tokens_;
    }
    ++line_number_;
    if (keyword.empty()) fail("empty file: expected the header line");
    fail("truncated file: expected '" + std::string(keyword) + "' but the file ended");
  }

  // Checks the current record's token count (keyword included).
  void expect_size(std::size_t count) const {
    if (tokens_.size() != count) {
      if (incomplete_line_) {
        fail("truncated file: the last line stops after " + std::to_string(tokens_.size() - 1) + " of the " +
             std::to_string(count - 1) + " values of '" + tokens_.front() + "'");
      }
      fail("'" + tokens_.front() + "' needs " + std::to_string(count - 1) + " values, found " +
           std::to_string(tokens_.size() - 1) + " (truncated or malformed line)");
    }
  }

  [[nodiscard]] double to_double(std::size_t index, std::string_view field) const {
    double value = 0.0;
    parse(index, field, value);
    return value;
  }
  [[nodiscard]] float to_float(std::size_t index, std::string_view field) const {
    float value = 0.0F;
    parse(index, field, value);
    return value;
  }
  [[nodiscard]] int to_int(std::size_t index, std::string_view field, int minimum) const {
    int value = 0;
    parse(index, field, value);
    if (value < minimum) {
      fail(std::string(field) + " must be at least " + std::to_string(minimum) + ", found " + std::to_string(value));
    }
    return value;
  }

  [[nodiscard]] bool incomplete_line() const { return incomplete_line_; }

  [[nodiscard]] bool at_end() {
    std::string line;
    while (std::getline(stream_, line)) {
      ++line_number_;
      if (line.find_first_not_of(" \t\r") != std::string::npos) return false;
    }
    return true;
  }

 private:
  template <typename T>
  void parse(std::size_t index, std::string_view field, T& value) const {
    const std::string& token = tokens_.at(index);
    const char* begin = token.data();
    const char* end = token.data() + token.size();
    const auto [stop, error] = std::from_chars(begin, end, value);
    if (error != std::errc() || stop != end) {
      fail("cannot read " + std::string(field) + " from '" + token + "'");
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) fail("NaN or infinite " + std::string(field) + ": '" + token + "'");
    }
  }

  std::filesystem::path path_;
  std::ifstream stream_;
  int line_number_ = 0;
  bool incomplete_line_ = false;
  std::vector<std::string> tokens_;
};

}  // namespace

void ReferenceModel::save(const std::filesystem::path& path) const {
  const std::size_t count = features.size();
  if (features.descriptors.rows != static_cast<int>(count) || stats.size() != count ||
      (count > 0 && (features.descriptors.cols != kDescriptorLength || features.descriptors.type() != CV_32F))) {
    throw ModelFileError(path.string() + ": cannot save an inconsistent model (" + std::to_string(count) +
                         " features, " + std::to_string(features.descriptors.rows) + "x" +
                         std::to_string(features.descriptors.cols) + " descriptors, " + std::to_string(stats.size()) +
                         " stats)");
  }
  for (const ReferenceView& view : views)
    if (view.features.descriptors.rows != static_cast<int>(view.features.size()) ||
        (!view.features.keypoints.empty() && view.features.descriptors.cols != kDescriptorLength))
      throw ModelFileError(path.string() + ": a reference view's descriptors do not match its keypoints");
  // Written under a temporary name and renamed into place: a failed save never leaves a
  // truncated model under the real name. The rename replaces only a regular file (never a
  // device, a FIFO, a folder or a link), and the temporary name must be free or a regular file.
  std::filesystem::path temporary = path;
  temporary += ".partial";
  for (const std::filesystem::path& p : {path, temporary}) {
    std::error_code ec;
    const auto status = std::filesystem::symlink_status(p, ec);
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
      throw ModelFileError(p.string() +
                           ": exists and is not a regular file (a device, FIFO, folder, socket or link): not replaced");
  }
  std::ofstream out(temporary, std::ios::trunc);
  if (!out) throw ModelFileError(path.string() + ": cannot open file for writing");

  // Header and model-level values.
  out << kMagic << ' ' << (edges ? 4 : 3) << '\n';
  out << "# docs/reference-model-format.md; lengths in px (u, v relative to the principal point), "
         "angles in rad, z_ref in m\n";
  out << "intrinsics " << format_double(intrinsics.fx) << ' ' << format_double(intrinsics.fy) << ' '
      << format_double(intrinsics.cx) << ' ' << format_double(intrinsics.cy) << ' ' << intrinsics.width << ' '
      << intrinsics.height << '\n';
  out << "z_ref " << format_double(z_ref) << '\n';
  const FacePlane face = face_plane();
  out << "plane " << format_double(face.normal.x()) << ' ' << format_double(face.normal.y()) << ' '
      << format_double(face.normal.z()) << ' ' << format_double(face.distance) << '\n';
  out << "structure " << (planar ? 1 : 0) << ' ' << format_double(plane_rms) << ' ' << depths.size();
  for (const double z : depths) out << ' ' << format_double(z);
  out << '\n';
  const SiftSettings taught = sift.value_or(SiftSettings{});
  out << "sift " << (sift ? 1 : 0) << ' ' << format_double(taught.contrast_threshold) << ' '
      << format_double(taught.edge_threshold) << ' ' << format_double(taught.sigma) << ' ' << taught.n_octave_layers;
  // The first octave only where teaching chose 0: files of the default keep their bytes and are
  // read by older builds.
  if (taught.first_octave != -1) out << ' ' << taught.first_octave;
  out << '\n';

  // The identification report.
  out << "report " << report.candidates << ' ' << report.after_ambiguity << ' ' << report.after_verification << ' '
      << report.views.size() << '\n';
  for (const ViewReport& view : report.views) {
    out << "view " << view.matched << ' ' << view.rejected_orientation << ' ' << view.rejected_epipolar << ' '
        << view.passed << ' ' << format_double(view.rotation) << '\n';
  }

  // One line per feature: keypoint, stats, descriptor.
  out << "features " << count << ' ' << kDescriptorLength << '\n';
  for (std::size_t i = 0; i < count; ++i) {
    const Keypoint& kp = features.keypoints[i];
    const FeatureStats& s = stats[i];
    out << "feature " << format_double(kp.u) << ' ' << format_double(kp.v) << ' ' << format_double(kp.phi) << ' '
        << format_double(kp.sigma) << ' ' << format_float(kp.response) << ' ' << kp.octave << ' ' << s.candidate_index
        << ' ' << s.views_matched << ' ' << s.views_passed;
    const float* row = features.descriptors.ptr<float>(static_cast<int>(i));
    for (int j = 0; j < kDescriptorLength; ++j) out << ' ' << format_float(row[j]);
    out << '\n';
  }

  // Additional reference views: pose, then one line per feature (keypoint, descriptor).
  out << "refviews " << views.size() << '\n';
  for (const ReferenceView& view : views) {
    out << "refview";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out << ' ' << format_double(view.X_RV.linear()(r, c));
    for (int r = 0; r < 3; ++r) out << ' ' << format_double(view.X_RV.translation()(r));
    out << ' ' << view.features.size() << '\n';
    for (std::size_t i = 0; i < view.features.size(); ++i) {
      const Keypoint& kp = view.features.keypoints[i];
      out << "vfeature " << format_double(kp.u) << ' ' << format_double(kp.v) << ' ' << format_double(kp.phi) << ' '
          << format_double(kp.sigma) << ' ' << format_float(kp.response) << ' ' << kp.octave;
      const float* row = view.features.descriptors.ptr<float>(static_cast<int>(i));
      for (int j = 0; j < kDescriptorLength; ++j) out << ' ' << format_float(row[j]);
      out << '\n';
    }
  }
  // The edge model (format 4): the mesh in the reference camera frame, then the virtual points.
  if (edges) {
    out << "edges " << edges->vertices.size() << ' ' << edges->triangles.size() << ' ' << edges->points.size() << ' '
        << format_double(edges->sigma) << '\n';
    for (const Eigen::Vector3d& v : edges->vertices)
      out << "vertex " << format_double(v.x()) << ' ' << format_double(v.y()) << ' ' << format_double(v.z()) << '\n';
    for (const auto& t : edges->triangles) out << "triangle " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    for (std::size_t i = 0; i < edges->points.size(); ++i) {
      const Eigen::Vector3d& p = edges->points[i];
      const Eigen::Vector3d& d = edges->directions[i];
      out << "vpoint " << format_double(p.x()) << ' ' << format_double(p.y()) << ' ' << format_double(p.z()) << ' '
          << format_double(d.x()) << ' ' << format_double(d.y()) << ' ' << format_double(d.z()) << '\n';
    }
  }
  out << "end\n";
  out.close();
  std::error_code ignored;
  if (out.fail()) {
    std::filesystem::remove(temporary, ignored);
    throw ModelFileError(path.string() + ": write failed");
  }
  std::error_code renamed;
  std::filesystem::rename(temporary, path, renamed);
  if (renamed) {
    std::filesystem::remove(temporary, ignored);
    throw ModelFileError(path.string() + ": cannot put the model in place: " + renamed.message());
  }
}

namespace {

// Fields 1-6 of a feature line: u v phi sigma response octave.
Keypoint read_keypoint(const RecordReader& reader) {
  Keypoint kp;
  kp.u = reader.to_double(1, "u");
  kp.v = reader.to_double(2, "v");
  kp.phi = reader.to_double(3, "phi");
  kp.sigma = reader.to_double(4, "sigma");
  kp.response = reader.to_float(5, "response");
  kp.octave = reader.to_int(6, "octave", std::numeric_limits<int>::min());
  // Values no image can have: the moments divide by sigma and sum positions.
  if (!(std::abs(kp.u) <= kMaxPosition && std::abs(kp.v) <= kMaxPosition) || !std::isfinite(kp.phi))
    reader.fail("a feature's u and v must be within " + std::to_string(static_cast<int>(kMaxPosition)) +
                " px and phi finite");
  if (!(kp.sigma > 0.0 && kp.sigma <= kMaxSigma))
    reader.fail("a feature's sigma must be in (0, " + std::to_string(static_cast<int>(kMaxSigma)) + "] px");
  return kp;
}

}  // namespace

ReferenceModel ReferenceModel::load(const std::filesystem::path& path) {
  RecordReader reader(path);
  ReferenceModel model;
  int version = 0;

  // Header: magic and version.
  {
    const auto& header = reader.next("");
    if (header.front() != kMagic) {
      reader.fail("not a reference model: the header must be '" + std::string(kMagic) + " " +
                  std::to_string(kReferenceModelFormatVersion) + "'");
    }
    reader.expect_size(2);
    version = reader.to_int(1, "format version", 0);
    if (version < 1 || version > kReferenceModelFormatVersion) {
      reader.fail("unsupported format version " + std::to_string(version) + " (this build reads 1 to " +
                  std::to_string(kReferenceModelFormatVersion) + "; teach the model again with this build)");
    }
  }

  // Intrinsics and reference depth.
  reader.next("intrinsics");
  reader.expect_size(7);
  model.intrinsics.fx = reader.to_double(1, "fx");
  model.intrinsics.fy = reader.to_double(2, "fy");
  model.intrinsics.cx = reader.to_double(3, "cx");
  model.intrinsics.cy = reader.to_double(4, "cy");
  model.intrinsics.width = reader.to_int(5, "width", 1);
  model.intrinsics.height = reader.to_int(6, "height", 1);
  if (!(model.intrinsics.fx > 0.0) || !(model.intrinsics.fy > 0.0)) {
    reader.fail("focal lengths must be positive");
  }
  if (!(model.intrinsics.fx <= kMaxFocal && model.intrinsics.fy <= kMaxFocal))
    reader.fail("focal lengths must be at most " + std::to_string(static_cast<int>(kMaxFocal)) + " px");
  if (model.intrinsics.width > kMaxImageSide || model.intrinsics.height > kMaxImageSide)
    reader.fail("the image size must be at most " + std::to_string(kMaxImageSide) + " px a side");
  try {
    model.intrinsics.validate();  // finite, square pixels (the moments' one focal length)
  } catch (const std::invalid_argument& e) {
    reader.fail(e.what());
  }
  reader.next("z_ref");
  reader.expect_size(2);
  model.z_ref = reader.to_double(1, "z_ref");
  if (!(model.z_ref > 0.0)) reader.fail("z_ref must be positive");
  if (!(model.z_ref >= kMinZRef && model.z_ref <= kMaxZRef))
    reader.fail("z_ref must be in [0.0001, 100] m, got " + std::to_string(model.z_ref));
  model.plane = FacePlane::fronto_parallel(model.z_ref);
  if (version >= 2) {
    reader.next("plane");
    reader.expect_size(5);
    const Eigen::Vector3d n(reader.to_double(1, "plane normal x"), reader.to_double(2, "plane normal y"),
                            reader.to_double(3, "plane normal z"));
    const double d = reader.to_double(4, "plane distance");
    if (std::abs(n.norm() - 1.0) > 1e-6) reader.fail("the plane normal must be a unit vector");
    if (!(d > 0.0)) reader.fail("the plane distance must be positive");
    model.plane = FacePlane{n, d};
  }
  std::size_t depth_count = 0;
  if (version >= 3) {
    // structure PLANAR RMS N z_1 ... z_N (depth per feature; nan where unknown).
    const auto& tokens = reader.next("structure");
    if (tokens.size() < 4) reader.expect_size(4);
    const int planar = reader.to_int(1, "planar flag", 0);
    if (planar > 1) reader.fail("the planar flag must be 0 or 1");
    model.planar = planar == 1;
    model.plane_rms = reader.to_double(2, "plane rms");
    const int n = reader.to_int(3, "depth count", 0);
    depth_count = static_cast<std::size_t>(n);
    reader.expect_size(4 + depth_count);
    model.depths.reserve(depth_count);
    for (std::size_t k = 0; k < depth_count; ++k) {
      const std::string& token = tokens[4 + k];
      if (token == "nan") {
        model.depths.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      const double z = reader.to_double(4 + k, "depth");
      if (!(z > 0.0)) reader.fail("depths must be positive (or nan)");
      model.depths.push_back(z);
    }
  }
  if (version >= 3) {
    // sift SET CONTRAST EDGE SIGMA LAYERS [FIRST_OCTAVE] (SET 0: the model carries no settings;
    // FIRST_OCTAVE -1 when absent).
    const std::size_t sift_tokens = reader.next("sift").size();
    if (sift_tokens != 7) reader.expect_size(6);
    const int set = reader.to_int(1, "sift settings flag", 0);
    SiftSettings settings;
    settings.contrast_threshold = reader.to_double(2, "contrast threshold");
    settings.edge_threshold = reader.to_double(3, "edge threshold");
    settings.sigma = reader.to_double(4, "sigma");
    settings.n_octave_layers = reader.to_int(5, "octave layers", 1);
    if (sift_tokens == 7) {
      settings.first_octave = reader.to_int(6, "first octave", -1);
      if (settings.first_octave > 0) reader.fail("the first octave must be -1 or 0");
    }
    if (set > 1) reader.fail("the sift settings flag must be 0 or 1");
    if (!(settings.contrast_threshold > 0.0 && settings.contrast_threshold < 1.0))
      reader.fail("the contrast threshold must be in (0, 1)");
    if (!(settings.edge_threshold > 0.0) || !(settings.sigma > 0.0) || settings.n_octave_layers > 16)
      reader.fail("edge threshold and sigma must be positive, octave layers 1 to 16");
    if (!(settings.edge_threshold <= 1000.0) || !(settings.sigma >= 0.1 && settings.sigma <= 10.0))
      reader.fail("the edge threshold must be at most 1000 and sigma in [0.1, 10] px");
    if (set == 1) model.sift = settings;
  }

  // Identification report.
  reader.next("report");
  reader.expect_size(5);
  model.report.candidates = reader.to_int(1, "candidates", 0);
  model.report.after_ambiguity = reader.to_int(2, "after_ambiguity", 0);
  model.report.after_verification = reader.to_int(3, "after_verification", 0);
  const int view_count = reader.to_int(4, "view count", 0);
  for (int k = 0; k < view_count; ++k) {
    reader.next("view");
    reader.expect_size(6);
    ViewReport view;
    view.matched = reader.to_int(1, "matched", 0);
    view.rejected_orientation = reader.to_int(2, "rejected_orientation", 0);
    view.rejected_epipolar = reader.to_int(3, "rejected_epipolar", 0);
    view.passed = reader.to_int(4, "passed", 0);
    view.rotation = reader.to_double(5, "rotation");
    model.report.views.push_back(view);
  }

  // Features.
  reader.next("features");
  reader.expect_size(3);
  const int count = reader.to_int(1, "feature count", 0);
  const int length = reader.to_int(2, "descriptor length", 0);
  if (length != kDescriptorLength) {
    reader.fail("wrong descriptor length " + std::to_string(length) + " (expected " +
                std::to_string(kDescriptorLength) + ")");
  }
  // A declared count is checked against the file's size before anything is allocated: every
  // feature line holds at least 2 bytes per field.
  std::error_code size_error;
  const auto file_bytes = std::filesystem::file_size(path, size_error);
  auto check_count = [&](int n, std::size_t fields, const char* what) {
    if (!size_error && static_cast<std::uintmax_t>(n) * 2U * fields > file_bytes)
      reader.fail("declares " + std::to_string(n) + " " + what + " but the file has only " +
                  std::to_string(file_bytes) + " bytes (truncated or corrupt)");
  };
  check_count(count, 10U + kDescriptorLength, "features");
  model.features.descriptors = cv::Mat(count, kDescriptorLength, CV_32F);
  for (int i = 0; i < count; ++i) {
    const auto& tokens = reader.next("feature");
    if (tokens.size() != 10U + kDescriptorLength) {
      if (tokens.size() > 10U && !reader.incomplete_line()) {
        reader.fail("wrong descriptor length " + std::to_string(tokens.size() - 10U) + " in feature " +
                    std::to_string(i) + " (expected " + std::to_string(kDescriptorLength) + ")");
      }
      reader.expect_size(10U + kDescriptorLength);
    }
    const Keypoint kp = read_keypoint(reader);
    FeatureStats s;
    s.candidate_index = reader.to_int(7, "candidate_index", 0);
    s.views_matched = reader.to_int(8, "views_matched", 0);
    s.views_passed = reader.to_int(9, "views_passed", 0);
    float* row = model.features.descriptors.ptr<float>(i);
    for (int j = 0; j < kDescriptorLength; ++j) {
      row[j] = reader.to_float(10U + static_cast<std::size_t>(j), "descriptor value");
    }
    model.features.keypoints.push_back(kp);
    model.stats.push_back(s);
  }
  if (depth_count != 0 && depth_count != model.features.keypoints.size())
    reader.fail("the structure record has " + std::to_string(depth_count) + " depths for " +
                std::to_string(model.features.keypoints.size()) + " features");

  if (version >= 2) {
    reader.next("refviews");
    reader.expect_size(2);
    const int view_count = reader.to_int(1, "reference view count", 0);
    check_count(view_count, 14U, "reference views");
    for (int v = 0; v < view_count; ++v) {
      reader.next("refview");
      reader.expect_size(14);
      ReferenceView view;
      Eigen::Matrix3d R;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R(r, c) = reader.to_double(static_cast<std::size_t>(1 + 3 * r + c), "rotation");
      if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0.0)
        reader.fail("the view rotation is not a rotation matrix");
      view.X_RV.linear() = R;
      for (int r = 0; r < 3; ++r)
        view.X_RV.translation()(r) = reader.to_double(static_cast<std::size_t>(10 + r), "translation");
      const int n = reader.to_int(13, "view feature count", 0);
      check_count(n, 7U + kDescriptorLength, "view features");
      std::vector<float> values;
      for (int i = 0; i < n; ++i) {
        const auto& tokens = reader.next("vfeature");
        if (tokens.size() != 7U + kDescriptorLength) reader.expect_size(7U + kDescriptorLength);
        const Keypoint kp = read_keypoint(reader);
        for (int j = 0; j < kDescriptorLength; ++j)
          values.push_back(reader.to_float(7U + static_cast<std::size_t>(j), "descriptor value"));
        view.features.keypoints.push_back(kp);
      }
      view.features.descriptors = cv::Mat(n, kDescriptorLength, CV_32F);
      if (n > 0) std::copy(values.begin(), values.end(), view.features.descriptors.ptr<float>(0));
      model.views.push_back(std::move(view));
    }
  }

  if (version >= 4) {
    // edges VERTICES TRIANGLES POINTS SIGMA, then the records.
    reader.next("edges");
    reader.expect_size(5);
    const int nv = reader.to_int(1, "edge model vertex count", 0);
    const int nt = reader.to_int(2, "edge model triangle count", 0);
    const int np = reader.to_int(3, "edge model point count", 0);
    check_count(nv, 4U, "edge model vertices");
    check_count(nt, 4U, "edge model triangles");
    check_count(np, 7U, "edge model points");
    EdgeModel e;
    e.sigma = reader.to_double(4, "edge model sigma");
    for (int i = 0; i < nv; ++i) {
      reader.next("vertex");
      reader.expect_size(4);
      e.vertices.emplace_back(reader.to_double(1, "x"), reader.to_double(2, "y"), reader.to_double(3, "z"));
    }
    for (int i = 0; i < nt; ++i) {
      reader.next("triangle");
      reader.expect_size(4);
      e.triangles.push_back({reader.to_int(1, "vertex index", 0), reader.to_int(2, "vertex index", 0),
                             reader.to_int(3, "vertex index", 0)});
    }
    for (int i = 0; i < np; ++i) {
      reader.next("vpoint");
      reader.expect_size(7);
      e.points.emplace_back(reader.to_double(1, "x"), reader.to_double(2, "y"), reader.to_double(3, "z"));
      e.directions.emplace_back(reader.to_double(4, "dx"), reader.to_double(5, "dy"), reader.to_double(6, "dz"));
    }
    try {
      e.validate();
    } catch (const std::invalid_argument& error) {
      reader.fail(error.what());
    }
    if (e.empty()) reader.fail("the edge model has no triangles");
    if (e.points.size() != model.features.keypoints.size())
      reader.fail("the edge model has " + std::to_string(e.points.size()) + " virtual points for " +
                  std::to_string(model.features.keypoints.size()) + " features");
    model.edges = std::move(e);
  }

  // Terminator: guards against files cut exactly at a line boundary.
  reader.next("end");
  reader.expect_size(1);
  if (!reader.at_end()) reader.fail("unexpected content after 'end'");
  return model;
}

}  // namespace siftservo::servo
