// The files of `siftservo teach --image`: the camera's intrinsics and the verification views'
// poses. Both are untrusted input, checked before and after they are parsed; errors are
// cli::UsageError (bad input) naming the option, the file and the problem.
#include "siftservo/demo/camera_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "siftservo/cli/cli.hpp"
#include "siftservo/demo/outputs.hpp"

namespace siftservo::demo {

namespace fs = std::filesystem;

/// The deepest nesting of a camera file's text before OpenCV's parser sees it (which recurses
/// per level): brackets and braces (YAML flow, JSON), XML elements, and YAML block indentation
/// (two spaces a level). Stops counting past `limit`.
namespace {

int nesting_depth(const std::string& text, int limit) {
  int brackets = 0, elements = 0, deepest = 0;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < text.size() && deepest <= limit; ++i) {
    const char c = text[i];
    if (c == '[' || c == '{') deepest = std::max(deepest, ++brackets);
    if ((c == ']' || c == '}') && brackets > 0) --brackets;
    if (c == '<' && i + 1 < text.size()) {
      const char n = text[i + 1];
      const std::size_t close = text.find('>', i);
      const bool self_closing = close != std::string::npos && close > i && text[close - 1] == '/';
      if (n == '/') {
        if (elements > 0) --elements;
      } else if (n != '?' && n != '!' && !self_closing) {
        deepest = std::max(deepest, ++elements);
      }
    }
    if (c == '\n' || i == 0) {
      line_start = c == '\n' ? i + 1 : 0;
      std::size_t j = line_start;
      while (j < text.size() && (text[j] == ' ' || text[j] == '\t')) ++j;
      deepest = std::max(deepest, static_cast<int>((j - line_start) / 2));
    }
  }
  return deepest;
}

}  // namespace

servo::Intrinsics read_camera_file(const std::string& file, int width, int height) {
  servo::Intrinsics K;
  K.width = width;
  K.height = height;
  cv::FileStorage fs;
  // A camera file is a few lines: a regular file of at most 1 MiB, nested at most 32 levels.
  constexpr std::uintmax_t kMaxCameraFile = 1U << 20U;
  constexpr int kMaxCameraNesting = 32;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": not a regular file");
  if (fs::file_size(file, ec) > kMaxCameraFile)
    throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": larger than 1 MiB; not a camera file");
  try {
    // OpenCV reads YAML only after a "%YAML:1.0" line: plain YAML files get it added.
    std::ifstream in(file);
    std::stringstream text;
    text << in.rdbuf();
    std::string content = text.str();
    if (const int depth = nesting_depth(content, kMaxCameraNesting); depth > kMaxCameraNesting)
      throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": nested more than " +
                                                std::to_string(kMaxCameraNesting) + " levels deep; not a camera file");
    const std::string ext = fs::path(file).extension().string();
    // A key given twice (OpenCV would take one of them silently): YAML and JSON read by yaml-cpp
    // for their top-level keys first (a text it cannot read is left to OpenCV's verdict).
    if (ext == ".yaml" || ext == ".yml" || ext == ".json") {
      std::string plain = content;
      if (plain.rfind("%YAML", 0) == 0) plain = plain.substr(std::min(plain.size(), plain.find('\n')));
      YAML::Node root;
      try {
        root = YAML::Load(plain);
      } catch (const YAML::Exception&) {
        root = YAML::Node();
      }
      if (root.IsMap()) {
        std::set<std::string> seen;
        for (const auto& entry : root)
          if (entry.first.IsScalar() && !seen.insert(entry.first.Scalar()).second)
            throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": key '" + entry.first.Scalar() +
                                                      "' given twice (line " +
                                                      std::to_string(entry.first.Mark().line + 1) + ")");
      }
    }
    if ((ext == ".yaml" || ext == ".yml") && content.rfind("%YAML", 0) != 0) content = "%YAML:1.0\n" + content;
    fs.open(content, cv::FileStorage::READ | cv::FileStorage::MEMORY |
                         ((ext == ".yaml" || ext == ".yml") ? cv::FileStorage::FORMAT_YAML : 0));
  } catch (const cv::Exception&) {
    throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": not a YAML, JSON or XML file OpenCV can read");
  }
  if (!fs.isOpened()) throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": cannot read it");
  // Every number a plain finite number (a list or a string where a number belongs is an error).
  auto number = [&](const char* key) {
    const cv::FileNode n = fs[key];
    if (!n.isInt() && !n.isReal())
      throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": " + key + ": expected a number");
    const double v = static_cast<double>(n);
    if (!std::isfinite(v)) throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": " + key + ": not finite");
    return v;
  };
  // A size the file states must be the image's.
  for (const auto& [w_key, h_key] : {std::pair{"width", "height"}, std::pair{"image_width", "image_height"}}) {
    if (!fs[w_key].empty() && number(w_key) != width)
      throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": " + w_key + " " + std::to_string(number(w_key)) +
                                                " is not the image's width " + std::to_string(width));
    if (!fs[h_key].empty() && number(h_key) != height)
      throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": " + h_key + " " + std::to_string(number(h_key)) +
                                                " is not the image's height " + std::to_string(height));
  }
  cv::Mat M;
  if (const cv::FileNode m = fs["camera_matrix"]; !m.empty()) {  // OpenCV's calibration output
    // Its declared size before OpenCV allocates for it.
    if (m.isMap() && (static_cast<int>(m["rows"]) != 3 || static_cast<int>(m["cols"]) != 3))
      throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": camera_matrix is not 3x3");
    try {
      m >> M;
    } catch (const cv::Exception&) {
      throw cli::UsageError(cli::kBadInput,
                            "--camera: " + file + ": camera_matrix is not a 3x3 matrix OpenCV can read");
    }
  }
  if (!M.empty()) {
    if (M.rows != 3 || M.cols != 3)
      throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": camera_matrix is not 3x3");
    M.convertTo(M, CV_64F);
    K.fx = M.at<double>(0, 0);
    K.fy = M.at<double>(1, 1);
    K.cx = M.at<double>(0, 2);
    K.cy = M.at<double>(1, 2);
  } else {
    if (fs["fx"].empty())
      throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": needs fx (and fy, cx, cy) or camera_matrix");
    K.fx = number("fx");
    K.fy = fs["fy"].empty() ? K.fx : number("fy");
    K.cx = fs["cx"].empty() ? 0.5 * (width - 1) : number("cx");
    K.cy = fs["cy"].empty() ? 0.5 * (height - 1) : number("cy");
  }
  if (!(K.fx > 0 && K.fy > 0 && std::isfinite(K.fx) && std::isfinite(K.fy) && std::isfinite(K.cx) &&
        std::isfinite(K.cy)))
    throw cli::UsageError(cli::kBadInput,
                          "--camera: " + file + ": focal lengths must be finite and > 0, the principal point finite");
  // The principal point within the image (a calibration of another camera size is not this one).
  if (K.cx < 0.0 || K.cx > width || K.cy < 0.0 || K.cy > height)
    throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": the principal point (" + std::to_string(K.cx) +
                                              ", " + std::to_string(K.cy) + ") is outside the " +
                                              std::to_string(width) + "x" + std::to_string(height) + " image");
  try {
    K.validate();
  } catch (const std::invalid_argument& e) {
    throw cli::UsageError(cli::kBadInput, "--camera: " + file + ": " + e.what());
  }
  return K;
}

/// Lines "FILE x y z rx ry rz": the view camera's pose in the reference camera frame (metres, a
/// rotation vector in radians); '#' comments.
std::vector<servo::VerificationImage> read_view_poses(const std::string& dir, const std::string& poses,
                                                      const cv::Size& size) {
  constexpr std::size_t kMaxViews = 256;
  std::ifstream in(poses);
  if (!in) throw cli::UsageError(cli::kBadInput, "--poses: cannot read " + poses);
  auto blank = [](const std::string& l) {
    return l.find_first_not_of(" \t\r") == std::string::npos || l[l.find_first_not_of(" \t")] == '#';
  };
  std::vector<std::string> lines;
  std::size_t entries = 0;
  for (std::string line; std::getline(in, line);) {
    entries += blank(line) ? 0 : 1;
    // Teaching's cost grows with the views: 256 is far beyond what identification needs (8).
    if (entries > kMaxViews)
      throw cli::UsageError(cli::kBadInput, poses + ":" + std::to_string(lines.size() + 1) + ": more than " +
                                                std::to_string(kMaxViews) + " verification views");
    lines.push_back(std::move(line));
  }
  std::vector<servo::VerificationImage> views;
  for (int number = 1; number <= static_cast<int>(lines.size()); ++number) {
    const std::string& line = lines[static_cast<std::size_t>(number - 1)];
    if (blank(line)) continue;
    std::istringstream split(line);
    std::string name;
    double p[6];
    if (!(split >> name >> p[0] >> p[1] >> p[2] >> p[3] >> p[4] >> p[5]) ||
        !std::all_of(p, p + 6, [](double v) { return std::isfinite(v); }))
      throw cli::UsageError(cli::kBadInput, poses + ":" + std::to_string(number) +
                                                ": expected 'FILE x y z rx ry rz' (m, rotation vector in rad)");
    servo::VerificationImage view;
    const fs::path file = fs::path(dir) / name;
    view.image = read_user_image(file, cv::IMREAD_GRAYSCALE, poses + ":" + std::to_string(number));
    if (view.image.size() != size)
      throw cli::UsageError(cli::kBadInput, file.string() + ": the views must have the reference image's size");
    const Eigen::Vector3d r(p[3], p[4], p[5]);
    view.X_RV.linear() =
        r.norm() > 0 ? Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    view.X_RV.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    views.push_back(std::move(view));
  }
  if (views.empty()) throw cli::UsageError(cli::kBadInput, "--poses: " + poses + " names no view");
  return views;
}

}  // namespace siftservo::demo
