// demo::Episode, the step interface over Episode::Impl (episode_impl.hpp), and run_episode, the
// built-in loop over the same state machine.
#include <cmath>

#include "episode_impl.hpp"
#include "siftservo/demo/episode.hpp"

namespace siftservo::demo {

Episode::Episode(Scenario scenario, std::vector<TaughtTarget> taught, sim::Renderer& renderer, EpisodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(scenario), std::move(taught), renderer, std::move(options))) {}

Episode::~Episode() = default;

void Episode::require_started() const {
  if (!impl_->started()) throw EpisodeError("the episode has not started (or was finished): call reset() first");
}

Observation Episode::reset(std::optional<std::uint64_t> seed) {
  impl_->start(seed);
  impl_->next_target();
  return impl_->observe();
}

namespace {

double reward_of(const synth::TaskError& e) {
  return -(std::hypot(e.x_mm, e.y_mm, e.z_mm) + std::hypot(e.alpha_deg, e.beta_deg, e.gamma_deg));
}

}  // namespace

Transition Episode::step(const servo::Vector6d& camera_twist) {
  if (!camera_twist.allFinite()) throw std::invalid_argument("action: the camera twist must be finite");
  return advance_step(&camera_twist);
}

Transition Episode::servo_step() { return advance_step(nullptr); }

Transition Episode::step_joints(const Eigen::VectorXd& joint_velocities) {
  require_started();
  const servo::Vector6d twist = impl_->camera_twist_for_joints(joint_velocities);
  return advance_step(&twist);
}

servo::Vector6d Episode::Impl::camera_twist_for_joints(const Eigen::VectorXd& qdot) const {
  const robot::Arm* arm = gripper_->arm();
  if (arm == nullptr)
    throw EpisodeError("joint velocities need an arm: the gripper of " + s_.name +
                       " floats (episode.robot: floating; choose arm6 or katana5)");
  const int n = arm->model().dofs();
  if (qdot.size() != n)
    throw std::invalid_argument("joint_velocities: expected " + std::to_string(n) + " values (the arm's joints), got " +
                                std::to_string(qdot.size()));
  if (!qdot.allFinite()) throw std::invalid_argument("joint_velocities must be finite");
  // The palm's twist in the base frame, then the camera's, in the camera frame.
  const Eigen::MatrixXd J_B = robot::tool_jacobian(arm->model(), arm->q(), gripper_description_.X_FP);
  const robot::Vector6d t_B = J_B * qdot;
  const Eigen::Matrix3d R_WB = arm->base_pose().linear();
  const Eigen::Vector3d w_W = R_WB * t_B.tail<3>();
  const Eigen::Isometry3d X_WC = gripper_->camera_pose();
  const Eigen::Vector3d v_W =
      R_WB * t_B.head<3>() + w_W.cross(X_WC.translation() - gripper_->palm_pose().translation());
  servo::Vector6d twist_C;
  twist_C << X_WC.linear().transpose() * v_W, X_WC.linear().transpose() * w_W;
  return twist_C;
}

Transition Episode::advance_step(const servo::Vector6d* user) {
  Impl& e = *impl_;
  require_started();
  if (!e.fault().empty() && e.done()) throw EpisodeError("the episode ended on an arm fault: " + e.fault());
  if (e.done()) throw EpisodeError("the episode has ended (every target finished): call reset() for a new one");
  if (user == nullptr && e.waiting_for_grasp())
    throw EpisodeError("the servo of " + e.target_name() + " has converged: call grasp() (or step() to go on)");
  Transition t;
  t.info.target = e.target_name();
  t.info.target_index = static_cast<int>(e.current_index());
  e.last_failed_.reset();
  const std::size_t rows = e.result().log.size();
  const bool more = e.servo_once(user);
  if (e.result().log.size() > rows) t.info.record = e.result().log[rows];
  if (!more) {
    if (e.waiting_for_grasp()) {
      t.info.converged = true;
    } else {
      // The servo ended without convergence: the target's outcome, then the next target.
      e.end_target(false);
      e.next_target();
    }
  }
  t.info.outcome = e.last_failed_;
  t.observation = e.observe();
  t.info.step = e.current_step();
  t.info.state = e.state();
  t.info.task = e.task_error_now();
  t.info.fault = e.fault();
  if (e.target_active()) {
    const Impl::Perception& p = e.perceive();
    t.info.pipeline = p.out;
    t.info.residual = p.residual;
    t.info.features_ok = p.ok;
  }
  t.reward = reward_of(t.info.task);
  t.terminated = e.done() && !e.truncated();
  t.truncated = e.done() && e.truncated();
  return t;
}

TargetOutcome Episode::grasp() {
  Impl& e = *impl_;
  require_started();
  if (!e.target_active()) {
    if (!e.fault().empty()) throw EpisodeError("the episode ended on an arm fault: " + e.fault());
    throw EpisodeError("no target to grasp: the episode has ended; call reset() for a new one");
  }
  e.end_target(true);
  TargetOutcome outcome = e.result().targets.back();
  e.next_target();
  return outcome;
}

const Observation& Episode::observe() {
  require_started();
  return impl_->observe();
}

cv::Mat Episode::render_observer(cv::Size size) {
  require_started();
  return impl_->render_observer(size);
}

bool Episode::done() const { return impl_->started() && impl_->done(); }
synth::TaskError Episode::task_error() const {
  require_started();
  return impl_->task_error_now();
}
const std::vector<servo::Keypoint>& Episode::reference_features() const { return impl_->reference_features(); }
std::size_t Episode::target_index() const { return impl_->current_index(); }
const std::vector<std::pair<std::string, double>>& Episode::randomized() const { return impl_->draw().values; }
std::uint64_t Episode::seed() const { return impl_->seed(); }
const Scenario& Episode::scenario() const { return impl_->scenario(); }
const EpisodeResult& Episode::result() const { return impl_->result(); }

EpisodeResult Episode::finish() {
  require_started();
  return impl_->finish();
}

EpisodeResult run_episode(const Scenario& scenario, const std::vector<TaughtTarget>& taught, sim::Renderer& renderer,
                          const EpisodeOptions& options) {
  Episode::Impl e(scenario, taught, renderer, options);
  // The scenario's own seed, as written (and its randomize section drawn from it).
  e.start(std::nullopt);
  while (e.next_target()) {
    while (e.servo_once(nullptr)) {
    }
    e.end_target(false);
  }
  return e.finish();
}

}  // namespace siftservo::demo
