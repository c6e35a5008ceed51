// drop_clutter: one fresh Bullet world per drop, with the objects settled so far at their poses.
#include "siftservo/sim/clutter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace siftservo::sim {

namespace {

/// splitmix64: a portable stream of 64-bit draws (the standard distributions differ between
/// library implementations).
struct Draws {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31U);
  }
  /// Uniform in [0, 1).
  double unit() { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }
  double in(double lo, double hi) { return lo + (hi - lo) * unit(); }
};

double extreme_z(const Model& model, const Eigen::Isometry3d& X, bool highest) {
  double z = highest ? -1e300 : 1e300;
  for (const Eigen::Vector3d& p : model.all_positions()) {
    const double v = (X * p).z();
    z = highest ? std::max(z, v) : std::min(z, v);
  }
  return z;
}

/// Steps on while anything still moves (a slide down a pile), at most 2 s more.
void settle(World& world, const WorldDescription& d) {
  for (int more = 0; more < 4; ++more) {
    double fastest = 0.0;
    for (const ObjectDescription& o : d.objects) fastest = std::max(fastest, world.linear_velocity(o.name).norm());
    if (fastest < 0.005) return;
    world.step(0.5);
  }
}

}  // namespace

std::vector<ObjectDescription> drop_clutter(const WorldDescription& base, const ClutterDescription& c,
                                            std::vector<ClutterObject>* log) {
  if (!c.centre_xy.allFinite() || !c.size.allFinite() || c.size.minCoeff() <= 0.0)
    throw SimError("clutter: region centre and size must be finite, size > 0");
  if (!(c.drop_height >= 0.0 && c.drop_height <= 1.0) || !(c.max_tilt >= 0.0 && c.max_tilt <= std::numbers::pi / 2) ||
      !(c.settle_time > 0.0 && c.settle_time <= 10.0))
    throw SimError("clutter: drop_height in [0, 1] m, tilt in [0, 90] deg and settle_time in (0, 10] s");
  // The drop order: every copy of every item, shuffled by the seed (Fisher-Yates).
  struct Pending {
    const ClutterItem* item;
    std::string name;
  };
  std::vector<Pending> order;
  for (const ClutterItem& item : c.items) {
    if (!item.object.model) throw SimError("clutter: item '" + item.object.name + "' has no model");
    for (int k = 1; k <= item.count; ++k)
      order.push_back({&item, item.count == 1 ? item.object.name : item.object.name + "_" + std::to_string(k)});
  }
  Draws draws{c.seed ^ 0x636c7574746572ULL};
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[draws.next() % i]);

  WorldDescription d = base;
  if (c.tray) d.trays.push_back(*c.tray);
  const double table = d.table.top_height;
  const Eigen::Vector2d half = c.size / 2 + Eigen::Vector2d::Constant(0.02);
  for (const Pending& p : order) {
    bool placed = false;
    for (int attempt = 1; attempt <= 8 && !placed; ++attempt) {
      ObjectDescription o = p.item->object;
      o.name = p.name;
      const double x = draws.in(-c.size.x() / 2, c.size.x() / 2), y = draws.in(-c.size.y() / 2, c.size.y() / 2);
      const double yaw = draws.in(-std::numbers::pi, std::numbers::pi);
      const double tilt_axis = draws.in(-std::numbers::pi, std::numbers::pi), tilt = draws.in(0.0, c.max_tilt);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(tilt_axis), std::sin(tilt_axis), 0.0)))
                       .toRotationMatrix() *
                   p.item->R_rest;
      X.translation() = Eigen::Vector3d(c.centre_xy.x() + x, c.centre_xy.y() + y, 0.0);
      double top = table;
      for (const ObjectDescription& s : d.objects) top = std::max(top, extreme_z(*s.model, s.X_WO, true));
      X.translation().z() = top + c.drop_height - extreme_z(*o.model, X, false);
      o.X_WO = X;
      WorldDescription trial = d;
      trial.objects.push_back(o);
      World world(trial);
      world.step(c.settle_time);
      settle(world, trial);
      const Eigen::Isometry3d settled = world.pose(o.name);
      const Eigen::Vector2d off = settled.translation().head<2>() - c.centre_xy;
      if (settled.translation().z() < table || std::abs(off.x()) > half.x() || std::abs(off.y()) > half.y()) continue;
      for (ObjectDescription& s : trial.objects) s.X_WO = world.pose(s.name);
      d.objects = std::move(trial.objects);
      placed = true;
      if (log != nullptr) log->push_back({p.name, p.item->object.name, settled, attempt});
    }
    if (!placed)
      throw SimError("clutter: item '" + p.item->object.name + "' (" + p.name +
                     ") did not settle inside the region in 8 drops (a larger region or fewer objects)");
  }
  // A world built from the poses starts without the contacts' history: what leaned on a
  // neighbour may slide once more. Rebuilt until a fresh world keeps them (at most 3 times).
  for (int round = 0; round < 3; ++round) {
    World world(d);
    world.step(0.5);
    settle(world, d);
    double moved = 0.0;
    for (ObjectDescription& s : d.objects) {
      const Eigen::Isometry3d X = world.pose(s.name);
      moved = std::max(moved, (X.translation() - s.X_WO.translation()).norm());
      s.X_WO = X;
    }
    if (moved < 0.001) break;
  }
  // The log's poses are the final ones (later drops push earlier objects).
  if (log != nullptr)
    for (ClutterObject& o : *log)
      for (const ObjectDescription& s : d.objects)
        if (s.name == o.name) o.X_WO = s.X_WO;
  return d.objects;
}

}  // namespace siftservo::sim
