// Gripper: a kinematic palm integrated from a limited twist each physics step, two dynamic
// fingers on btSliderConstraints with force-limited linear motors. Every Bullet object is owned
// by a std::unique_ptr and removed from the dynamics world before it is deleted.
#include "siftservo/grasp/gripper.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "siftservo/sim/bullet_access.hpp"
#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/types.hpp"

namespace siftservo::grasp {

using sim::check_pose;
using sim::from_bullet;
using sim::to_bullet;

namespace {

constexpr btScalar kMargin = 0.001F;        // [m] collision margin (Bullet's 0.04 is too large)
constexpr double kSettledSpeed = 0.002;     // [m/s] opening rate below which fingers are at rest
constexpr int kSettledSteps = 12;           // consecutive steps at rest -> settled
constexpr double kContactDistance = 0.002;  // [m] contact points closer than this count
constexpr double kGoalTolerance = 1e-6;     // [m] / [rad] palm motion snaps to the goal within
constexpr double kBrakeMargin = 0.9;        // palm motion brakes at 90 % of the accel limit
constexpr double kArmGoalDistance = 2e-4;   // [m] an arm's palm motion ends within this
constexpr double kArmGoalAngle = 2e-3;      // [rad]

void check_positive(double value, const char* name) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream os;
    os << "gripper: " << name << " must be finite and > 0 (got " << value << ")";
    throw sim::SimError(os.str());
  }
}

/// Scales v down to norm <= limit, keeping its direction.
Eigen::Vector3d clamp_norm(const Eigen::Vector3d& v, double limit) {
  const double n = v.norm();
  return n > limit ? Eigen::Vector3d(v * (limit / n)) : v;
}

/// Highest speed from which decelerating by accel * h per step of h stops within `distance`
/// (discrete braking: n steps at speeds n, n-1, ..., 1 times accel * h).
double braking_speed(double distance, double accel, double h) {
  const double n = (std::sqrt(1.0 + 8.0 * distance / (accel * h * h)) - 1.0) / 2.0;
  return accel * h * n;
}

/// Rotation vector (axis * angle) of R.
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

}  // namespace

Eigen::Isometry3d default_palm_mount(double palm_thickness) {
  Eigen::Isometry3d X_FP = Eigen::Isometry3d::Identity();
  X_FP.translation() = Eigen::Vector3d(0.0, 0.0, palm_thickness / 2.0);
  return X_FP;
}

Eigen::Isometry3d default_camera_mount(double palm_thickness) {
  Eigen::Isometry3d X_PC = Eigen::Isometry3d::Identity();
  X_PC.translation() = Eigen::Vector3d(0.0, 0.0, palm_thickness / 2.0);
  return X_PC;
}

void GripperDescription::validate() const {
  if (!palm_size.allFinite() || palm_size.minCoeff() <= 0.0)
    throw sim::SimError("gripper: palm_size must be finite and > 0");
  check_positive(finger_length, "finger_length");
  check_positive(finger_thickness, "finger_thickness");
  check_positive(finger_width, "finger_width");
  check_positive(max_opening, "max_opening");
  check_positive(finger_force, "finger_force");
  check_positive(finger_speed, "finger_speed");
  check_positive(finger_mass, "finger_mass");
  if (!std::isfinite(finger_friction) || finger_friction < 0.0)
    throw sim::SimError("gripper: finger_friction must be finite and >= 0");
  check_positive(max_linear_speed, "max_linear_speed");
  check_positive(max_angular_speed, "max_angular_speed");
  check_positive(max_linear_accel, "max_linear_accel");
  check_positive(max_angular_accel, "max_angular_accel");
  if (solver_iterations < 1 || solver_iterations > 1000)
    throw sim::SimError("gripper: solver_iterations must be in [1, 1000] (got " + std::to_string(solver_iterations) +
                        ")");
  check_pose(X_PC, "gripper: X_PC");
  check_pose(X_FP, "gripper: X_FP");
}

struct Gripper::Impl {
  struct Part {
    std::unique_ptr<btBoxShape> shape;
    std::unique_ptr<btDefaultMotionState> motion;
    std::unique_ptr<btRigidBody> body;
  };
  enum class Mode { kTwist, kMotion, kStop };

  sim::World* world = nullptr;
  btDiscreteDynamicsWorld* bullet = nullptr;
  GripperDescription d;
  Part palm;
  std::array<Part, 2> fingers;  // a at +x, b at -x
  std::array<std::unique_ptr<btSliderConstraint>, 2> sliders;
  std::shared_ptr<const sim::Model> palm_model, finger_model;

  // Palm state (double precision, authoritative): pose and current camera twist in C.
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_C = Eigen::Vector3d::Zero(), w_C = Eigen::Vector3d::Zero();
  Mode mode = Mode::kStop;
  Eigen::Vector3d v_C_command = Eigen::Vector3d::Zero(), w_C_command = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_WP_goal = Eigen::Isometry3d::Identity();
  double motion_speed = 0.0;
  bool at_goal = true;
  // The carrier frame's velocity (world); `carried` while it is not zero.
  Eigen::Vector3d carrier_W = Eigen::Vector3d::Zero();
  bool carried = false;

  // The arm carrying the palm (null: floating). Declared before nothing that it outlives: the
  // destructor body removes the palm and fingers first, then the members go (arm last of all).
  std::unique_ptr<robot::Arm> arm;
  bool held_joints = false;  // continuous mode: hold held_qdot
  Eigen::VectorXd held_qdot;

  // Fingers.
  bool closing = false;
  double last_opening = 0.0;
  int rest_steps = 0;

  ~Impl() {
    if (bullet == nullptr) return;
    for (auto& s : sliders)
      if (s) bullet->removeConstraint(s.get());
    for (auto& f : fingers)
      if (f.body) bullet->removeRigidBody(f.body.get());
    if (palm.body) bullet->removeRigidBody(palm.body.get());
  }

  [[nodiscard]] double dt() const { return world->time_step(); }
  double open_width = 0.0;  // set_open_width (max_opening from the start)
  [[nodiscard]] double finger_offset_z() const { return d.palm_size.z() / 2 + d.finger_length / 2; }

  [[nodiscard]] Eigen::Isometry3d finger_pose(int i) const {
    return from_bullet(fingers[static_cast<std::size_t>(i)].body->getWorldTransform());
  }

  [[nodiscard]] double opening() const {
    const Eigen::Vector3d delta = finger_pose(0).translation() - finger_pose(1).translation();
    return (X_WP.linear().transpose() * delta).x() - d.finger_thickness;
  }

  void set_finger_motors() {
    const double v = closing ? -d.finger_speed : d.finger_speed;  // outwards positive
    sliders[0]->setTargetLinMotorVelocity(static_cast<btScalar>(v));
    sliders[1]->setTargetLinMotorVelocity(static_cast<btScalar>(-v));
    rest_steps = 0;
    for (auto& f : fingers) f.body->activate(true);
  }

  /// The carrier's velocity in the camera frame now (zero when not carried).
  [[nodiscard]] Eigen::Vector3d carrier_camera() const {
    if (!carried) return Eigen::Vector3d::Zero();
    return (X_WP * d.X_PC).linear().transpose() * carrier_W;
  }

  /// Desired camera twist (in C) of a palm motion toward the goal: braking profile on the
  /// remaining distance and angle, converted from palm-origin velocity to the camera point.
  void motion_twist(Eigen::Vector3d& v_des_C, Eigen::Vector3d& w_des_C) {
    const Eigen::Vector3d dp = X_WP_goal.translation() - X_WP.translation();
    const Eigen::Vector3d dr = rotation_vector(X_WP_goal.linear() * X_WP.linear().transpose());
    const double h = dt();
    const double distance = dp.norm(), angle = dr.norm();
    Eigen::Vector3d v_W = Eigen::Vector3d::Zero(), w_W = Eigen::Vector3d::Zero();
    if (distance > 0.0) {
      double speed =
          std::min({motion_speed, d.max_linear_speed, braking_speed(distance, kBrakeMargin * d.max_linear_accel, h)});
      speed = std::min(speed, distance / h);  // land on the goal, never past it
      v_W = dp * (speed / distance);
    }
    if (angle > 0.0) {
      double rate = std::min(d.max_angular_speed, braking_speed(angle, kBrakeMargin * d.max_angular_accel, h));
      rate = std::min(rate, angle / h);
      w_W = dr * (rate / angle);
    }
    // Camera point velocity: v_C_W = v_P_W + w_W x (p_WC - p_WP).
    const Eigen::Isometry3d X_WC = X_WP * d.X_PC;
    const Eigen::Matrix3d R_CW = X_WC.linear().transpose();
    v_des_C = R_CW * (v_W + w_W.cross(X_WC.translation() - X_WP.translation()));
    w_des_C = R_CW * w_W;
  }

  /// One fixed step of the palm: limited twist, then integrate the pose.
  void advance_palm() {
    const double h = dt();
    Eigen::Vector3d v_des = Eigen::Vector3d::Zero(), w_des = Eigen::Vector3d::Zero();
    if (mode == Mode::kTwist) {
      v_des = v_C_command;
      w_des = w_C_command;
    } else if (mode == Mode::kMotion && !at_goal) {
      motion_twist(v_des, w_des);
    }
    Eigen::Vector3d carrier_C = Eigen::Vector3d::Zero();
    if (carried) {
      // Every command is relative to the carrier: its velocity added at the camera point, the goal
      // of a palm motion carried along.
      carrier_C = carrier_camera();
      v_des += carrier_C;
      X_WP_goal.translation() += carrier_W * h;
    }
    // Speed limits, then acceleration limits (each part scaled as a vector).
    v_des = clamp_norm(v_des, d.max_linear_speed);
    w_des = clamp_norm(w_des, d.max_angular_speed);
    v_C += clamp_norm(v_des - v_C, d.max_linear_accel * h);
    w_C += clamp_norm(w_des - w_C, d.max_angular_accel * h);

    if (arm) {
      // The arm realises the limited twist: palm-origin velocity and angular velocity in the
      // world, resolved into joint velocities on the measured joints; the kinematic palm goes
      // where the flange will be after this step.
      if (mode == Mode::kTwist && held_joints) {
        (void)arm->command_joint_velocity(held_qdot, h);
      } else {
        const Eigen::Isometry3d X_WC = X_WP * d.X_PC;
        const Eigen::Vector3d w_W = X_WC.linear() * w_C;
        robot::Vector6d twist_W;
        twist_W << X_WC.linear() * v_C + w_W.cross(X_WP.translation() - X_WC.translation()), w_W;
        (void)arm->command_tool_twist(twist_W, h);
      }
      palm.motion->setWorldTransform(to_bullet(arm->commanded_tool_pose()));
      return;
    }

    // Integrate: camera twist -> world angular velocity and palm-origin velocity.
    const Eigen::Isometry3d X_WC = X_WP * d.X_PC;
    const Eigen::Vector3d w_W = X_WC.linear() * w_C;
    const Eigen::Vector3d v_P_W = X_WC.linear() * v_C + w_W.cross(X_WP.translation() - X_WC.translation());
    X_WP.translation() += v_P_W * h;
    const double angle = w_W.norm() * h;
    if (angle > 0.0) {
      Eigen::Matrix3d R = Eigen::AngleAxisd(angle, w_W.normalized()).toRotationMatrix() * X_WP.linear();
      X_WP.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    }

    // A palm motion ends at the goal, at rest.
    if (mode == Mode::kMotion && !at_goal) {
      const double distance = (X_WP_goal.translation() - X_WP.translation()).norm();
      const double angle_left = Eigen::AngleAxisd(X_WP_goal.linear() * X_WP.linear().transpose()).angle();
      if (distance < kGoalTolerance && angle_left < kGoalTolerance &&
          (v_C - carrier_C).norm() <= d.max_linear_accel * h && w_C.norm() <= d.max_angular_accel * h) {
        X_WP = X_WP_goal;
        if (carried)
          v_C = carrier_C;
        else
          v_C.setZero();
        w_C.setZero();
        at_goal = true;
      }
    }
    palm.motion->setWorldTransform(to_bullet(X_WP));
  }

  /// The linkage of a parallel gripper keeps the fingers symmetric about the palm centre. The two
  /// slider motors alone squeeze with equal forces and leave the held object's position along the
  /// jaws neutrally stable (it drifts and rocks between the pads), so a common-mode PD force centres
  /// the pair, limited to the finger force.
  void centre_fingers() {
    const Eigen::Matrix3d R_PW = X_WP.linear().transpose();
    const Eigen::Vector3d axis_W = X_WP.linear().col(0);
    const double x0 = (R_PW * (finger_pose(0).translation() - X_WP.translation())).x();
    const double x1 = (R_PW * (finger_pose(1).translation() - X_WP.translation())).x();
    const btVector3& v0 = fingers[0].body->getLinearVelocity();
    const btVector3& v1 = fingers[1].body->getLinearVelocity();
    const double rate = axis_W.dot(Eigen::Vector3d(v0.x(), v0.y(), v0.z()) + Eigen::Vector3d(v1.x(), v1.y(), v1.z()));
    constexpr double kStiffness = 2000.0;  // [N/m] of the asymmetry x0 + x1
    constexpr double kDamping = 90.0;      // [N s/m]
    const double force = std::clamp(-kStiffness * (x0 + x1) - kDamping * rate, -d.finger_force, d.finger_force);
    const Eigen::Vector3d f_W = 0.5 * force * axis_W;
    for (auto& f : fingers)
      f.body->applyCentralForce(
          btVector3(static_cast<btScalar>(f_W.x()), static_cast<btScalar>(f_W.y()), static_cast<btScalar>(f_W.z())));
  }

  void after_step() {
    if (arm) {
      const double h = dt();
      (void)h;
      X_WP = arm->commanded_tool_pose();
      // A palm motion ends at the goal, at rest, within what the joint motors track.
      if (mode == Mode::kMotion && !at_goal) {
        const double distance = (X_WP_goal.translation() - X_WP.translation()).norm();
        const double angle_left = Eigen::AngleAxisd(X_WP_goal.linear() * X_WP.linear().transpose()).angle();
        const Eigen::Vector3d carrier_C = carrier_camera();
        if (distance < kArmGoalDistance && angle_left < kArmGoalAngle &&
            (v_C - carrier_C).norm() <= 2.0 * d.max_linear_accel * h && w_C.norm() <= 2.0 * d.max_angular_accel * h) {
          if (carried)
            v_C = carrier_C;
          else
            v_C.setZero();
          w_C.setZero();
          at_goal = true;
        }
      }
    }
    const double o = opening();
    const double rate = std::abs(o - last_opening) / dt();
    last_opening = o;
    rest_steps = rate < kSettledSpeed ? rest_steps + 1 : 0;
  }
};

Gripper::Gripper(sim::World& world, const GripperDescription& description, const ArmMount& mount)
    : impl_(std::make_unique<Impl>()) {
  description.validate();
  impl_->arm = std::make_unique<robot::Arm>(world, mount.model, mount.X_WB, mount.q0, description.X_FP, mount.options);
  build(world, description, impl_->arm->commanded_tool_pose());
  // The palm and the fingers sit on the flange: no contacts between them and the arm's links.
  for (btCollisionObject* link : impl_->arm->colliders()) {
    impl_->palm.body->setIgnoreCollisionCheck(link, true);
    for (auto& f : impl_->fingers) f.body->setIgnoreCollisionCheck(link, true);
  }
  impl_->palm.motion->setWorldTransform(to_bullet(impl_->arm->commanded_tool_pose()));
}

Gripper::Gripper(sim::World& world, const GripperDescription& description, const Eigen::Isometry3d& X_WP)
    : impl_(std::make_unique<Impl>()) {
  description.validate();
  build(world, description, X_WP);
}

void Gripper::build(sim::World& world, const GripperDescription& description, const Eigen::Isometry3d& X_WP) {
  check_pose(X_WP, "gripper: X_WP");
  Impl& g = *impl_;
  g.world = &world;
  g.d = description;
  g.X_WP = X_WP;
  g.X_WP_goal = X_WP;
  btDiscreteDynamicsWorld& bullet = sim::bullet_world(world);
  // Solver settings for a held grasp: more iterations, and two friction directions per contact
  // (with Bullet's single velocity-aligned direction a squeezed box slides out of the pads).
  bullet.getSolverInfo().m_numIterations = description.solver_iterations;
  bullet.getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;

  // Palm: kinematic box; Bullet derives its velocity from the motion state each step.
  const GripperDescription& d = g.d;
  g.palm.shape = std::make_unique<btBoxShape>(btVector3(static_cast<btScalar>(d.palm_size.x() / 2),
                                                        static_cast<btScalar>(d.palm_size.y() / 2),
                                                        static_cast<btScalar>(d.palm_size.z() / 2)));
  g.palm.shape->setMargin(kMargin);
  g.palm.motion = std::make_unique<btDefaultMotionState>(to_bullet(X_WP));
  {
    btRigidBody::btRigidBodyConstructionInfo info(0.0F, g.palm.motion.get(), g.palm.shape.get());
    info.m_friction = static_cast<btScalar>(d.finger_friction);
    g.palm.body = std::make_unique<btRigidBody>(info);
  }
  g.palm.body->setCollisionFlags(g.palm.body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  g.palm.body->setActivationState(DISABLE_DEACTIVATION);
  bullet.addRigidBody(g.palm.body.get());
  g.bullet = &bullet;  // from here on the destructor removes what was added

  // Fingers: dynamic boxes, fully open, on sliders along palm x with force-limited motors.
  const btVector3 half(static_cast<btScalar>(d.finger_thickness / 2), static_cast<btScalar>(d.finger_width / 2),
                       static_cast<btScalar>(d.finger_length / 2));
  const double x_open = d.max_opening / 2 + d.finger_thickness / 2;
  const double x_closed = d.finger_thickness / 2;
  for (int i = 0; i < 2; ++i) {
    const double sign = i == 0 ? 1.0 : -1.0;
    Impl::Part& f = g.fingers[static_cast<std::size_t>(i)];
    Eigen::Isometry3d X_PF = Eigen::Isometry3d::Identity();
    X_PF.translation() = Eigen::Vector3d(sign * x_open, 0.0, g.finger_offset_z());
    f.shape = std::make_unique<btBoxShape>(half);
    f.shape->setMargin(kMargin);
    btVector3 inertia(0, 0, 0);
    f.shape->calculateLocalInertia(static_cast<btScalar>(d.finger_mass), inertia);
    f.motion = std::make_unique<btDefaultMotionState>(to_bullet(X_WP * X_PF));
    btRigidBody::btRigidBodyConstructionInfo info(static_cast<btScalar>(d.finger_mass), f.motion.get(), f.shape.get(),
                                                  inertia);
    info.m_friction = static_cast<btScalar>(d.finger_friction);
    info.m_rollingFriction = 0.01F;
    info.m_spinningFriction = 0.01F;
    f.body = std::make_unique<btRigidBody>(info);
    f.body->setActivationState(DISABLE_DEACTIVATION);
    bullet.addRigidBody(f.body.get());

    // Slider frames: A on the palm at the finger's height, B at the finger centre; the slider
    // axis is the frames' x = palm x, and the linear position is the finger's palm-x coordinate.
    btTransform frame_palm = btTransform::getIdentity();
    frame_palm.setOrigin(btVector3(0, 0, static_cast<btScalar>(g.finger_offset_z())));
    const btTransform frame_finger = btTransform::getIdentity();
    auto slider = std::make_unique<btSliderConstraint>(*g.palm.body, *f.body, frame_palm, frame_finger, true);
    const double lo = i == 0 ? x_closed : -x_open;
    const double hi = i == 0 ? x_open : -x_closed;
    slider->setLowerLinLimit(static_cast<btScalar>(lo));
    slider->setUpperLinLimit(static_cast<btScalar>(hi));
    slider->setLowerAngLimit(0.0F);
    slider->setUpperAngLimit(0.0F);
    slider->setPoweredLinMotor(true);
    slider->setMaxLinMotorForce(static_cast<btScalar>(d.finger_force));
    bullet.addConstraint(slider.get(), true);  // no palm-finger collisions
    g.sliders[static_cast<std::size_t>(i)] = std::move(slider);
  }
  g.fingers[0].body->setIgnoreCollisionCheck(g.fingers[1].body.get(), true);
  g.fingers[1].body->setIgnoreCollisionCheck(g.fingers[0].body.get(), true);
  g.closing = false;
  g.open_width = d.max_opening;
  g.set_finger_motors();
  g.last_opening = g.opening();

  sim::Material metal;
  metal.name = "gripper_palm";
  metal.diffuse = Eigen::Vector3f(0.45F, 0.47F, 0.5F);
  g.palm_model = sim::make_box_model(d.palm_size, metal);
  sim::Material pad;
  pad.name = "gripper_finger";
  pad.diffuse = Eigen::Vector3f(0.15F, 0.15F, 0.17F);
  g.finger_model = sim::make_box_model(Eigen::Vector3d(d.finger_thickness, d.finger_width, d.finger_length), pad);
}

Gripper::~Gripper() = default;

void Gripper::command_camera_twist_held(const servo::Vector6d& twist_C) {
  command_camera_twist(twist_C);
  Impl& g = *impl_;
  if (!g.arm) return;
  // Joint velocities for this twist at the current joints (damped least squares, no
  // acceleration limit: command_joint_velocity applies the limits every step).
  const Eigen::Isometry3d X_WC = g.X_WP * g.d.X_PC;
  const Eigen::Vector3d w_W = X_WC.linear() * twist_C.tail<3>();
  robot::Vector6d twist_W;
  twist_W << X_WC.linear() * twist_C.head<3>() + w_W.cross(g.X_WP.translation() - X_WC.translation()), w_W;
  if (g.carried) twist_W.head<3>() += g.carrier_W;  // relative to the carrier frame
  const robot::RobotModel& m = g.arm->model();
  const Eigen::VectorXd q = g.arm->q();
  const Eigen::Matrix3d R_BW = g.arm->base_pose().linear().transpose();
  robot::Vector6d twist_B;
  twist_B << R_BW * twist_W.head<3>(), R_BW * twist_W.tail<3>();
  robot::ResolveOptions o;
  o.max_acceleration = Eigen::VectorXd::Constant(m.dofs(), 1e9);
  const robot::Resolution r =
      robot::resolve_twist(m, q, robot::tool_jacobian(m, q, g.d.X_FP), twist_B, g.arm->commanded_qdot(), g.dt(), o);
  g.held_qdot = r.qdot;
  g.held_joints = true;
}

void Gripper::command_camera_twist(const servo::Vector6d& twist_C) {
  if (!twist_C.allFinite()) {
    std::ostringstream os;
    os << "Gripper::command_camera_twist: twist is not finite (" << twist_C.transpose() << ")";
    throw sim::SimError(os.str());
  }
  impl_->held_joints = false;
  impl_->mode = Impl::Mode::kTwist;
  impl_->v_C_command = twist_C.head<3>();
  impl_->w_C_command = twist_C.tail<3>();
  impl_->at_goal = false;
}

void Gripper::command_palm_motion(const Eigen::Isometry3d& X_WP_goal, double speed) {
  impl_->held_joints = false;
  check_pose(X_WP_goal, "Gripper::command_palm_motion: goal");
  if (!std::isfinite(speed) || speed <= 0.0)
    throw sim::SimError("Gripper::command_palm_motion: speed must be finite and > 0 (got " + std::to_string(speed) +
                        ")");
  impl_->mode = Impl::Mode::kMotion;
  impl_->X_WP_goal = X_WP_goal;
  impl_->X_WP_goal.linear() = Eigen::Quaterniond(X_WP_goal.linear()).normalized().toRotationMatrix();
  impl_->motion_speed = speed;
  impl_->at_goal = false;
}

void Gripper::stop() {
  impl_->held_joints = false;
  impl_->mode = Impl::Mode::kStop;
  impl_->at_goal = false;
}

bool Gripper::motion_done() const {
  const Impl& g = *impl_;
  switch (g.mode) {
    case Impl::Mode::kTwist:
      return false;
    case Impl::Mode::kMotion:
      return g.at_goal;
    case Impl::Mode::kStop:
      // Carried: at rest in the carrier frame (the arm turns the frame by float-rounding amounts).
      if (g.carried) return (g.v_C - g.carrier_camera()).norm() <= 1e-6 && g.w_C.norm() <= 1e-9;
      return g.v_C.isZero(0.0) && g.w_C.isZero(0.0);
  }
  return false;
}

void Gripper::set_carrier_velocity(const Eigen::Vector3d& v_W) {
  if (!v_W.allFinite()) {
    std::ostringstream os;
    os << "Gripper::set_carrier_velocity: velocity is not finite (" << v_W.transpose() << ")";
    throw sim::SimError(os.str());
  }
  impl_->carrier_W = v_W;
  impl_->carried = !v_W.isZero(0.0);
  if (impl_->mode == Impl::Mode::kMotion) impl_->at_goal = false;  // to be reached again in the new frame
}

Eigen::Vector3d Gripper::carrier_velocity() const { return impl_->carrier_W; }

void Gripper::open() {
  impl_->closing = false;
  impl_->set_finger_motors();
}

void Gripper::set_open_width(double width) {
  Impl& g = *impl_;
  if (!std::isfinite(width)) throw sim::SimError("Gripper::set_open_width: width must be finite");
  g.open_width = std::clamp(width, g.d.finger_thickness, g.d.max_opening);
  // The sliders' outer limits: the pad (inner face) at half the width.
  const double x_open = g.open_width / 2 + g.d.finger_thickness / 2;
  g.sliders[0]->setUpperLinLimit(static_cast<btScalar>(x_open));
  g.sliders[1]->setLowerLinLimit(static_cast<btScalar>(-x_open));
}

double Gripper::open_width() const { return impl_->open_width; }

void Gripper::close() {
  impl_->closing = true;
  impl_->set_finger_motors();
}

bool Gripper::fingers_settled() const { return impl_->rest_steps >= kSettledSteps; }

double Gripper::opening() const { return impl_->opening(); }

void Gripper::step_n(int n) {
  if (n < 0) throw sim::SimError("Gripper::step_n: n must be >= 0 (got " + std::to_string(n) + ")");
  for (int i = 0; i < n; ++i) {
    impl_->advance_palm();
    impl_->centre_fingers();
    if (impl_->arm) impl_->arm->step(impl_->dt());
    impl_->world->step_n(1);
    impl_->after_step();
  }
}

void Gripper::step(double duration) {
  if (!std::isfinite(duration) || duration < 0.0)
    throw sim::SimError("Gripper::step: duration must be finite and >= 0 (got " + std::to_string(duration) + ")");
  if (duration == 0.0) return;
  step_n(static_cast<int>(std::max(1.0, std::round(duration / impl_->dt()))));
}

Eigen::Isometry3d Gripper::palm_pose() const { return impl_->X_WP; }

Eigen::Isometry3d Gripper::camera_pose() const { return impl_->X_WP * impl_->d.X_PC; }

servo::Vector6d Gripper::camera_twist() const {
  servo::Vector6d t;
  t << impl_->v_C, impl_->w_C;
  return t;
}

Eigen::Isometry3d Gripper::finger_pose(int index) const {
  if (index != 0 && index != 1)
    throw sim::SimError("Gripper::finger_pose: index must be 0 or 1 (got " + std::to_string(index) + ")");
  return impl_->finger_pose(index);
}

std::vector<sim::DrawItem> Gripper::draw_items() const {
  std::vector<sim::DrawItem> items{{impl_->palm_model, impl_->X_WP},
                                   {impl_->finger_model, impl_->finger_pose(0)},
                                   {impl_->finger_model, impl_->finger_pose(1)}};
  if (impl_->arm)
    for (auto& item : impl_->arm->draw_items()) items.push_back(std::move(item));
  return items;
}

bool Gripper::in_contact_with(const std::string& object_name) const {
  const Impl& g = *impl_;
  const auto names = g.world->object_names();
  if (std::find(names.begin(), names.end(), object_name) == names.end()) return false;
  // The world object's body: the dynamic body (not ours) at the object's ground-truth origin.
  const Eigen::Vector3d p = g.world->pose(object_name).translation();
  const btCollisionObject* object = nullptr;
  double best = 1e-5;
  const btCollisionObjectArray& all = g.bullet->getCollisionObjectArray();
  for (int i = 0; i < all.size(); ++i) {
    const btCollisionObject* o = all[i];
    if (o == g.palm.body.get() || o == g.fingers[0].body.get() || o == g.fingers[1].body.get()) continue;
    if (o->isStaticOrKinematicObject()) continue;
    const btVector3& q = o->getWorldTransform().getOrigin();
    const double e = (Eigen::Vector3d(q.x(), q.y(), q.z()) - p).norm();
    if (e < best) {
      best = e;
      object = o;
    }
  }
  if (object == nullptr) return false;
  std::array<bool, 2> touching{false, false};
  btDispatcher* dispatcher = g.bullet->getDispatcher();
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
    const btCollisionObject* a = manifold->getBody0();
    const btCollisionObject* b = manifold->getBody1();
    for (std::size_t f = 0; f < 2; ++f) {
      const btCollisionObject* finger = g.fingers[f].body.get();
      if (!((a == finger && b == object) || (b == finger && a == object))) continue;
      for (int c = 0; c < manifold->getNumContacts(); ++c)
        if (manifold->getContactPoint(c).getDistance() < kContactDistance) touching[f] = true;
    }
  }
  return touching[0] && touching[1];
}

const GripperDescription& Gripper::description() const { return impl_->d; }

const robot::Arm* Gripper::arm() const { return impl_->arm.get(); }

std::string Gripper::fault() const { return impl_->arm ? impl_->arm->fault() : std::string(); }

}  // namespace siftservo::grasp
