// Typed reads out of YAML nodes for the scene and scenario files: every problem is reported as
// "FILE:LINE:COL: KEY: PROBLEM". Readers of other file kinds derive and throw their own error type.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "siftservo/sim/types.hpp"

namespace siftservo::sim {

class YamlReader {
 public:
  explicit YamlReader(std::filesystem::path file) : file_(std::move(file)) {}
  virtual ~YamlReader() = default;
  YamlReader(const YamlReader&) = default;
  YamlReader& operator=(const YamlReader&) = default;

  /// "FILE:LINE:COL: KEY: PROBLEM" (line and column when the node has them).
  [[nodiscard]] std::string message(const YAML::Node& node, const std::string& key, const std::string& problem) const {
    std::ostringstream os;
    os << file_.string();
    if (node.IsDefined() && node.Mark().line >= 0) os << ':' << node.Mark().line + 1 << ':' << node.Mark().column + 1;
    os << ": " << key << ": " << problem;
    return os.str();
  }

  /// Throws the reader's error (raise(), SimError unless a derived reader throws its own) with message().
  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, const std::string& problem) const {
    fail_plain(message(node, key, problem));
  }

  /// Rejects keys not in `allowed` (typos are errors, not silently ignored), keys that are not
  /// plain names, and a key given twice (YAML parsers keep the first silently).
  void only_keys(const YAML::Node& map, const std::string& key, const std::set<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, key, "expected a mapping");
    std::map<std::string, int> seen;  // name -> line (1-based)
    for (const auto& entry : map) {
      if (!entry.first.IsScalar()) fail(entry.first, key, "a key must be a plain name, not a list or a mapping");
      const std::string name = entry.first.Scalar();
      const auto [at, fresh] = seen.emplace(name, entry.first.Mark().line + 1);
      if (!fresh)
        fail(entry.first, join(key, name), "duplicate key (first given at line " + std::to_string(at->second) + ")");
      if (allowed.count(name) == 0U) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(entry.first, join(key, name), "unknown key (allowed: " + list + ")");
      }
    }
  }

  /// A name that becomes part of output file names (objects, occluders, episodes): 1 to 64 of
  /// A-Z a-z 0-9 _ - . , not starting with a dot, so that it can never leave the output folder.
  std::string name(const YAML::Node& node, const std::string& key) const {
    const std::string n = text(node, key);
    bool ok = !n.empty() && n.size() <= 64 && n.front() != '.';
    for (const char c : n)
      ok = ok && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
                  c == '.');
    if (!ok)
      fail(node, key,
           "'" + n + "' is not a valid name: use 1 to 64 letters, digits, '_', '-' or '.', not starting with '.'");
    return n;
  }

  static std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

  double number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(node, key, "expected a number");
    try {
      const double v = node.as<double>();
      if (!std::isfinite(v)) fail(node, key, "must be finite (got '" + node.Scalar() + "')");
      return v;
    } catch (const YAML::Exception&) {
      fail(node, key, "expected a number, got '" + node.Scalar() + "'");
    }
  }

  double number_in(const YAML::Node& map, const std::string& parent, const std::string& name, double fallback,
                   double lo, double hi, bool lo_open = false) const {
    const YAML::Node node = map[name];
    if (!node) return fallback;
    const std::string key = join(parent, name);
    const double v = number(node, key);
    if (v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream os;
      os << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] (got " << v << ")";
      fail(node, key, os.str());
    }
    return v;
  }

  int integer_in(const YAML::Node& map, const std::string& parent, const std::string& name, int fallback, int lo,
                 int hi) const {
    const double v = number_in(map, parent, name, fallback, lo, hi);
    if (v != std::floor(v)) fail(map[name], join(parent, name), "expected a whole number");
    return static_cast<int>(v);
  }

  bool boolean(const YAML::Node& map, const std::string& parent, const std::string& name, bool fallback) const {
    const YAML::Node node = map[name];
    if (!node) return fallback;
    try {
      return node.as<bool>();
    } catch (const YAML::Exception&) {
      fail(node, join(parent, name), "expected true or false, got '" + node.Scalar() + "'");
    }
  }

  std::string text(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(node, key, "expected a string");
    return node.Scalar();
  }

  Eigen::VectorXd vector(const YAML::Node& node, const std::string& key, int n) const {
    if (!node.IsSequence() || static_cast<int>(node.size()) != n)
      fail(node, key, "expected a list of " + std::to_string(n) + " numbers");
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = number(node[static_cast<std::size_t>(i)], key + "[" + std::to_string(i) + "]");
    return v;
  }

  /// {xyz: [x, y, z], rpy_deg: [roll, pitch, yaw]} (both optional, default zero).
  Eigen::Isometry3d pose(const YAML::Node& node, const std::string& key,
                         const std::set<std::string>& extra = {}) const {
    std::set<std::string> allowed{"xyz", "rpy_deg"};
    allowed.insert(extra.begin(), extra.end());
    only_keys(node, key, allowed);
    Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
    Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
    if (node["xyz"]) xyz = vector(node["xyz"], join(key, "xyz"), 3);
    if (node["rpy_deg"]) rpy = vector(node["rpy_deg"], join(key, "rpy_deg"), 3) * kDegree;
    return pose_from_xyz_rpy(xyz.x(), xyz.y(), xyz.z(), rpy.x(), rpy.y(), rpy.z());
  }

  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

  /// The text of the reader's file; fails with "FILE: cannot open WHAT file".
  /// A scene or scenario file is text of at most this size: a larger one would cost the YAML
  /// parser seconds and gigabytes before any limit of its contents is checked (every list at its
  /// limit fits, in flow style).
  static constexpr std::uintmax_t kMaxFileBytes = 4U << 20U;

  [[nodiscard]] std::string read_file(const std::string& what) const {
    std::error_code ec;
    if (const auto size = std::filesystem::file_size(file_, ec); !ec && size > kMaxFileBytes)
      fail_plain(file_.string() + ": " + std::to_string(size) + " bytes: larger than 4 MiB; not a " + what + " file");
    std::ifstream in(file_);
    if (!in) fail_plain(file_.string() + ": cannot open " + what + " file");
    std::stringstream buffer;
    buffer << in.rdbuf();
    return buffer.str();
  }

  /// `text` parsed as one YAML mapping; fails with "FILE:LINE:COL: YAML syntax error: ..." or
  /// "FILE: the WHAT must be a YAML mapping".
  [[nodiscard]] YAML::Node parse_mapping(const std::string& text, const std::string& what) const {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      fail_plain(file_.string() + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                 ": YAML syntax error: " + e.msg);
    }
    if (!root.IsMap()) fail_plain(file_.string() + ": the " + what + " must be a YAML mapping");
    return root;
  }

  /// Runs `body` (a reader's walk over its document) and reports a yaml-cpp exception that gets
  /// past the reader's own checks (a node of one kind read as another) as the reader's error,
  /// with the file and the position, instead of letting it through without them.
  template <class Body>
  auto guarded(Body&& body) const -> decltype(body()) {
    try {
      return body();
    } catch (const YAML::Exception& e) {
      std::string at = file_.string();
      if (e.mark.line >= 0) at += ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1);
      fail_plain(at + ": unexpected YAML structure: " + e.msg);
    }
  }

 protected:
  static constexpr double kDegree = 3.14159265358979323846 / 180.0;

  /// Derived readers throw their own error type here; returning falls back to SimError.
  virtual void raise(const std::string& /*message*/) const {}

  /// Throws the reader's error with `text` as it is (no key).
  [[noreturn]] void fail_plain(const std::string& text) const {
    raise(text);
    throw SimError(text);
  }

 private:
  std::filesystem::path file_;
};

}  // namespace siftservo::sim
