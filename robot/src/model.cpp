// URDF reading through urdfdom; its parse messages are caught from console_bridge and put into
// the error, so that a user sees why a file was refused.
#include "siftservo/robot/model.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <numbers>
#include <sstream>

#include "siftservo/sim/process_guard.hpp"

#ifndef SIFTSERVO_ROBOT_DIR
#error "SIFTSERVO_ROBOT_DIR must name the source tree's assets/robots folder"
#endif

namespace siftservo::robot {

namespace {

/// Collects urdfdom's messages while one parse runs (console_bridge's handler is global).
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/, int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::mutex& parse_mutex() {
  static std::mutex m;
  return m;
}

Eigen::Isometry3d to_eigen(const urdf::Pose& p) {
  double x = 0, y = 0, z = 0, w = 1;
  p.rotation.getQuaternion(x, y, z, w);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

bool finite_pose(const urdf::Pose& p) {
  double x = 0, y = 0, z = 0, w = 1;
  p.rotation.getQuaternion(x, y, z, w);
  return std::isfinite(p.position.x) && std::isfinite(p.position.y) && std::isfinite(p.position.z) &&
         std::isfinite(x) && std::isfinite(y) && std::isfinite(z) && std::isfinite(w);
}

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) {
  throw RobotError(file.string() + ": " + what);
}

Shape to_shape(const urdf::GeometrySharedPtr& g, const urdf::Pose& origin, const std::filesystem::path& file,
               const std::string& where) {
  if (!g) fail(file, where + " has no geometry");
  if (!finite_pose(origin)) fail(file, where + ": origin is not finite");
  Shape s;
  s.X_LS = to_eigen(origin);
  switch (g->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*g);
      s.kind = Shape::Kind::kBox;
      s.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(*g);
      s.kind = Shape::Kind::kCylinder;
      s.size = Eigen::Vector3d(c.radius, c.radius, c.length);
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& c = static_cast<const urdf::Sphere&>(*g);
      s.kind = Shape::Kind::kSphere;
      s.size = Eigen::Vector3d(c.radius, c.radius, c.radius);
      break;
    }
    default:
      fail(file, where + ": only box, cylinder and sphere geometry is supported (meshes are not)");
  }
  if (!s.size.allFinite() || s.size.minCoeff() <= 0.0 || s.size.maxCoeff() > 10.0)
    fail(file, where + ": geometry size must be in (0, 10] m");
  return s;
}

}  // namespace

std::string RobotModel::label() const { return file.empty() ? name : file.string() + " (arm " + name + ")"; }

int RobotModel::dofs() const { return static_cast<int>(moving_joints().size()); }

std::vector<int> RobotModel::moving_joints() const {
  std::vector<int> out;
  for (std::size_t k = 0; k < joints.size(); ++k)
    if (!joints[k].fixed) out.push_back(static_cast<int>(k));
  return out;
}

std::vector<std::string> RobotModel::joint_names() const {
  std::vector<std::string> out;
  for (int k : moving_joints()) out.push_back(joints[static_cast<std::size_t>(k)].name);
  return out;
}

namespace {
template <typename F>
Eigen::VectorXd per_joint(const RobotModel& m, F f) {
  const auto moving = m.moving_joints();
  Eigen::VectorXd v(static_cast<Eigen::Index>(moving.size()));
  for (std::size_t i = 0; i < moving.size(); ++i)
    v(static_cast<Eigen::Index>(i)) = f(m.joints[static_cast<std::size_t>(moving[i])]);
  return v;
}
}  // namespace

Eigen::VectorXd RobotModel::lower_limits() const {
  return per_joint(*this, [](const Joint& j) { return j.lower; });
}
Eigen::VectorXd RobotModel::upper_limits() const {
  return per_joint(*this, [](const Joint& j) { return j.upper; });
}
Eigen::VectorXd RobotModel::velocity_limits() const {
  return per_joint(*this, [](const Joint& j) { return j.max_velocity; });
}
Eigen::VectorXd RobotModel::effort_limits() const {
  return per_joint(*this, [](const Joint& j) { return j.max_effort; });
}

namespace {

/// The deepest element nesting of an XML text, by a scan of its tags (comments, CDATA,
/// declarations and processing instructions skipped; quotes in attributes respected); stops
/// counting past `limit`. The URDF parser recurses per level: a text nested too deep is refused
/// before it sees it.
int xml_depth(const std::string& xml, int limit) {
  int depth = 0, deepest = 0;
  for (std::size_t i = xml.find('<'); i != std::string::npos && deepest <= limit; i = xml.find('<', i)) {
    if (xml.compare(i, 4, "<!--") == 0) {
      i = xml.find("-->", i);
      if (i == std::string::npos) break;
      continue;
    }
    if (xml.compare(i, 9, "<![CDATA[") == 0) {
      i = xml.find("]]>", i);
      if (i == std::string::npos) break;
      continue;
    }
    // The tag's end, outside quoted attribute values.
    std::size_t j = i + 1;
    char quote = 0;
    for (; j < xml.size(); ++j) {
      if (quote != 0) {
        if (xml[j] == quote) quote = 0;
      } else if (xml[j] == '"' || xml[j] == '\'') {
        quote = xml[j];
      } else if (xml[j] == '>') {
        break;
      }
    }
    if (j >= xml.size()) break;
    const char first = i + 1 < xml.size() ? xml[i + 1] : '\0';
    if (first == '/') {
      depth = std::max(0, depth - 1);
    } else if (first != '?' && first != '!' && xml[j - 1] != '/') {
      deepest = std::max(deepest, ++depth);
    }
    i = j;
  }
  return deepest;
}

/// urdfdom's parse of `xml`, its messages in `messages` (null when it refused the text).
urdf::ModelInterfaceSharedPtr parse_with_urdfdom(const std::string& xml, std::string& messages) {
  urdf::ModelInterfaceSharedPtr urdf;
  const std::lock_guard<std::mutex> lock(parse_mutex());
  CaptureHandler capture;
  console_bridge::useOutputHandler(&capture);
  try {
    urdf = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    capture.messages += e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  messages = capture.messages;
  return urdf;
}

/// urdfdom on `xml` in a child process: returns when it finished there (parsed or refused: the
/// parse here repeats it on the same bytes), throws RobotError naming the file when it crashed,
/// hung or ran out of memory.
void parse_in_guarded_child(const std::string& xml, const std::filesystem::path& file, const UrdfReadLimits& limits) {
  if (!(limits.parse_timeout_s > 0.0) || limits.parse_memory_mib == 0)
    fail(file, "the URDF parse's timeout and memory limit must be > 0");
  sim::GuardLimits guard;
  guard.timeout_s = limits.parse_timeout_s;
  guard.memory_mib = limits.parse_memory_mib;
  guard.max_result_bytes = 16;
  // The lock is held across the fork, so no other thread is inside urdfdom or console_bridge (and
  // holds their locks) when the child starts; the child parses without taking it.
  const std::lock_guard<std::mutex> lock(parse_mutex());
  const sim::GuardResult result = sim::run_guarded(
      [&]() -> std::string {
        try {
          return urdf::parseURDF(xml) ? "parsed" : "refused";
        } catch (const std::exception&) {
          return "refused";
        }
      },
      guard);
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%g", limits.parse_timeout_s);
  switch (result.outcome) {
    case sim::GuardOutcome::kFinished:
      return;
    case sim::GuardOutcome::kSignalled:
      fail(file, "the URDF parser crashed on this file (" + result.detail + "); not an arm description");
    case sim::GuardOutcome::kTimedOut:
      fail(file, "the URDF parser did not finish within " + std::string(seconds) + " s");
    case sim::GuardOutcome::kOutOfMemory:
      fail(file, "the URDF parser ran out of its memory limit (" + std::to_string(limits.parse_memory_mib) + " MiB)");
    case sim::GuardOutcome::kFailed:
      break;
  }
  fail(file, "the URDF parser failed: " + result.detail);
}

}  // namespace

RobotModel parse_urdf(const std::string& xml, const std::filesystem::path& file, const UrdfReadLimits& limits) {
  // A URDF is a few levels deep (robot, link, visual, geometry, box).
  if (xml_depth(xml, limits.max_depth) > limits.max_depth)
    fail(file,
         "elements nested more than " + std::to_string(limits.max_depth) + " levels deep; not an arm description");
  if (limits.guarded) parse_in_guarded_child(xml, file, limits);
  std::string messages;
  const urdf::ModelInterfaceSharedPtr urdf = parse_with_urdfdom(xml, messages);
  if (!urdf) fail(file, "not a valid URDF" + (messages.empty() ? std::string() : " (" + messages + ")"));

  RobotModel model;
  model.name = urdf->getName();
  model.file = file;
  urdf::LinkConstSharedPtr link = urdf->getRoot();
  if (!link) fail(file, "the URDF has no root link");
  constexpr std::size_t kMaxLinks = 64;
  while (link) {
    if (model.links.size() >= kMaxLinks) fail(file, "more than 64 links");
    Link l;
    l.name = link->name;
    const std::string where = "link '" + l.name + "'";
    if (link->inertial) {
      const urdf::Inertial& in = *link->inertial;
      if (!finite_pose(in.origin)) fail(file, where + ": inertial origin is not finite");
      l.mass = in.mass;
      l.X_LI = to_eigen(in.origin);
      l.inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      if (!std::isfinite(l.mass) || l.mass <= 0.0 || l.mass > 1000.0)
        fail(file, where + ": mass must be in (0, 1000] kg");
      if (!l.inertia.allFinite() || l.inertia.diagonal().minCoeff() <= 0.0)
        fail(file, where + ": inertia must be finite with a positive diagonal");
    } else {
      // A link without inertia (the flange frame): a small point mass keeps Bullet stable.
      l.mass = 0.01;
      l.inertia = Eigen::Matrix3d::Identity() * 1e-6;
    }
    for (std::size_t v = 0; v < link->visual_array.size(); ++v) {
      const auto& vis = link->visual_array[v];
      Shape s = to_shape(vis->geometry, vis->origin, file, where + " visual " + std::to_string(v));
      if (vis->material) {
        const urdf::Color& c = vis->material->color;
        if (std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b))
          s.colour =
              Eigen::Vector3f(std::clamp(c.r, 0.0F, 1.0F), std::clamp(c.g, 0.0F, 1.0F), std::clamp(c.b, 0.0F, 1.0F));
      }
      l.visuals.push_back(s);
    }
    for (std::size_t c = 0; c < link->collision_array.size(); ++c) {
      const auto& col = link->collision_array[c];
      l.collisions.push_back(to_shape(col->geometry, col->origin, file, where + " collision " + std::to_string(c)));
    }
    model.links.push_back(std::move(l));

    if (link->child_links.empty()) break;
    if (link->child_links.size() > 1)
      fail(file, where + " has " + std::to_string(link->child_links.size()) +
                     " children; only serial chains (one child per link) are supported");
    const urdf::LinkConstSharedPtr child = link->child_links.front();
    const urdf::JointConstSharedPtr uj = child->parent_joint;
    if (!uj) fail(file, "link '" + child->name + "' has no parent joint");
    Joint j;
    j.name = uj->name;
    const std::string jw = "joint '" + j.name + "'";
    if (!finite_pose(uj->parent_to_joint_origin_transform)) fail(file, jw + ": origin is not finite");
    j.X_PJ = to_eigen(uj->parent_to_joint_origin_transform);
    switch (uj->type) {
      case urdf::Joint::FIXED:
        j.fixed = true;
        break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: {
        j.axis = Eigen::Vector3d(uj->axis.x, uj->axis.y, uj->axis.z);
        if (!j.axis.allFinite() || j.axis.norm() < 1e-9) fail(file, jw + ": axis must be a finite non-zero vector");
        j.axis.normalize();
        if (!uj->limits) fail(file, jw + ": needs a <limit> with velocity and effort");
        j.max_velocity = uj->limits->velocity;
        j.max_effort = uj->limits->effort;
        if (uj->type == urdf::Joint::CONTINUOUS) {
          j.lower = -2.0 * std::numbers::pi;
          j.upper = 2.0 * std::numbers::pi;
        } else {
          j.lower = uj->limits->lower;
          j.upper = uj->limits->upper;
          if (!std::isfinite(j.lower) || !std::isfinite(j.upper) || !(j.lower < j.upper))
            fail(file, jw + ": limits need lower < upper (got " + std::to_string(j.lower) + ", " +
                           std::to_string(j.upper) + ")");
        }
        if (!std::isfinite(j.max_velocity) || j.max_velocity <= 0.0) fail(file, jw + ": velocity limit must be > 0");
        if (!std::isfinite(j.max_effort) || j.max_effort <= 0.0) fail(file, jw + ": effort limit must be > 0");
        break;
      }
      default:
        fail(file, jw + ": only revolute, continuous and fixed joints are supported");
    }
    model.joints.push_back(j);
    link = child;
  }
  if (model.dofs() < 1) fail(file, "the chain has no moving joint");
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  constexpr double kPi = std::numbers::pi;
  if (model.name == "arm6" && model.dofs() == 6) {
    model.home.resize(6);
    model.home << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0;  // flange down in front of the base (-x)
  } else if (model.name == "katana5" && model.dofs() == 5) {
    model.home.resize(5);
    model.home << 0.0, 0.8, 1.3, 1.04, 0.0;  // flange down in front of the base (+x)
  } else {
    model.home = (0.5 * (lo + hi))
                     .cwiseMax(Eigen::VectorXd::Constant(lo.size(), -kPi))
                     .cwiseMin(Eigen::VectorXd::Constant(lo.size(), kPi));
  }
  model.home = model.home.cwiseMax(lo).cwiseMin(hi);
  return model;
}

RobotModel load_urdf(const std::filesystem::path& file, const UrdfReadLimits& limits) {
  std::error_code ec;
  // A regular file only: a FIFO or a device would block or never end.
  if (std::filesystem::exists(file, ec) && !std::filesystem::is_regular_file(file, ec))
    fail(file, "not a regular file");
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) fail(file, "cannot read the file (" + ec.message() + ")");
  if (size > 4U * 1024U * 1024U) fail(file, "larger than 4 MB; not an arm description");
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_urdf(text.str(), file, limits);
}

std::vector<std::string> builtin_robots() { return {"katana5", "arm6"}; }

std::filesystem::path builtin_robot_file(const std::string& name) {
  const auto known = builtin_robots();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw RobotError("unknown robot model '" + name + "' (known: " + list + ", floating)");
  }
  // The environment first, then the installed share folder, then the source tree this library
  // was built from (a build that was never installed).
  if (const char* dir = std::getenv("SIFTSERVO_ROBOTS"); dir != nullptr && *dir != '\0')
    return std::filesystem::path(dir) / (name + ".urdf");
  const std::filesystem::path installed = std::filesystem::path(SIFTSERVO_INSTALL_ROBOT_DIR) / (name + ".urdf");
  std::error_code ec;
  if (std::filesystem::exists(installed, ec)) return installed;
  return std::filesystem::path(SIFTSERVO_ROBOT_DIR) / (name + ".urdf");
}

}  // namespace siftservo::robot
