// The observer's view of an episode's world (episode.hpp): what it frames and what it draws.
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/robot_setup.hpp"
#include "siftservo/sim/scene_file.hpp"

namespace siftservo::demo {

std::vector<Eigen::Vector3d> observer_framed_points(const Scenario& s, const sim::World& world,
                                                    const std::vector<sim::DrawItem>& robot_items,
                                                    const std::vector<Eigen::Isometry3d>& cameras) {
  // The table is seen around them; framing all of it would make the objects small.
  std::vector<Eigen::Vector3d> points;
  std::vector<sim::DrawItem> objects;
  for (const sim::ObjectDescription& o : s.scene.world.objects) objects.push_back({o.model, world.pose(o.name)});
  append_item_corners(objects, points);
  append_item_corners(robot_items, points);
  for (const Eigen::Isometry3d& X : cameras) points.push_back(X.translation());
  // The drop zone: the gripper above it and the object put down, down to the table.
  const double table_z = s.scene.world.table.top_height;
  for (std::size_t i = 0; i < s.targets.size(); ++i) {
    const Eigen::Vector3d drop = drop_pose(s, i).translation();
    for (const double dx : {-0.08, 0.08})
      for (const double dy : {-0.08, 0.08})
        for (const double z : {drop.z() + 0.03, table_z}) points.emplace_back(drop.x() + dx, drop.y() + dy, z);
  }
  return points;
}

Observer make_observer(const Scenario& scenario, const sim::World& world, const std::vector<sim::DrawItem>& robot_items,
                       const std::vector<Eigen::Isometry3d>& cameras, cv::Size size) {
  return Observer(scenario.observer, observer_framed_points(scenario, world, robot_items, cameras), size.width,
                  size.height);
}

sim::SceneView observer_view(const Scenario& scenario, const sim::World& world, const Observer& observer,
                             const std::vector<sim::DrawItem>& robot_items, bool shadows) {
  sim::SceneView view = sim::make_scene_view(scenario.scene, world, 0);
  view.camera = observer.camera();
  view.X_WC = observer.pose(world.time());
  view.items.insert(view.items.end(), robot_items.begin(), robot_items.end());
  view.noise_sigma = 0.0;
  view.pixel_samples = 1;               // the video's outside view: its centre samples are enough to watch
  view.background_texture = cv::Mat();  // a backdrop meant for the wrist camera's view
  view.shadows = shadows && (observer.spec().shadows || scenario.scene.shadows);
  return view;
}

}  // namespace siftservo::demo
