// ExoSim implementation: the btMultiBody built from ExoskeletonModel, the substep loop, contacts,
// falls, harness, randomization and sensors. See exo_sim.hpp and docs/model.md.
#include "phasesync_sim/exo_sim.hpp"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace phasesync_sim {

namespace {

using phasesync::kNumBodies;
using phasesync::kNumJoints;
using phasesync::kPadsPerFoot;

constexpr double kGravity = 9.81;
// Virtual root links (prismatic x, prismatic z): tiny but non-zero mass keeps Bullet's
// articulated-body factorization regular; 2e-4 kg against 19.8 kg of device (1e-5 relative).
constexpr double kVirtualMassKg = 1e-4;
constexpr double kVirtualInertia = 1e-8;
constexpr double kVirtualColliderRadius = 0.01;
// Bullet link indices: 0 = prismatic x, 1 = prismatic z, 2 = torso (pitch), 3 + j = child of joint
// j.
constexpr int kLinkX = 0;
constexpr int kLinkZ = 1;
constexpr int kLinkTorso = 2;
constexpr int kNumLinks = 3 + kNumJoints;
constexpr int link_of_body(int body) noexcept {
  return body == 0 ? kLinkTorso : 2 + body;
}
constexpr int body_of_link(int link) noexcept {
  return link == kLinkTorso ? 0 : (link > kLinkTorso ? link - 2 : -1);
}
constexpr int link_of_joint(int joint) noexcept {
  return 3 + joint;
}
constexpr bool is_foot_body(int body) noexcept {
  return body == phasesync::index(phasesync::Body::LeftFoot) ||
         body == phasesync::index(phasesync::Body::RightFoot);
}
// Collision filter groups: robot colliders touch only the ground; virtual colliders touch nothing.
constexpr int kGroupGround = 1 << 6;
constexpr int kGroupRobot = 1 << 7;
constexpr int kGroupVirtual = 1 << 8;

btVector3 to_bt(const Vec3& v) {
  return btVector3(v.x(), v.y(), v.z());
}
Vec3 to_eigen(const btVector3& v) {
  return Vec3(v.x(), v.y(), v.z());
}
btVector3 to_bt_diag(const Vec3& v) {
  return btVector3(v.x(), v.y(), v.z());
}

}  // namespace

const char* fall_reason_name(FallReason reason) noexcept {
  switch (reason) {
    case FallReason::None:
      return "none";
    case FallReason::TorsoTooLow:
      return "torso_too_low";
    case FallReason::PitchLimit:
      return "pitch_limit";
    case FallReason::NonFootContact:
      return "non_foot_contact";
  }
  return "invalid";
}

double pitch_from_quaternion(const Quat& q) noexcept {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  return std::atan2(r(0, 2), r(0, 0));
}

RootState root_state_from_torso(const BodyState& torso) noexcept {
  RootState root;
  root.x_m = torso.position_m.x();
  root.z_m = torso.position_m.z();
  root.pitch_rad = pitch_from_quaternion(torso.orientation);
  root.x_velocity_mps = torso.linear_velocity_mps.x();
  root.z_velocity_mps = torso.linear_velocity_mps.z();
  root.pitch_velocity_radps = torso.angular_velocity_radps.y();
  return root;
}

double standing_height_m(const Model& model) noexcept {
  return model.thigh_length_m + model.shank_length_m + model.ankle_height_m;
}

RootState place_on_ground(const Model& model, RootState root, const JointVector& q,
                          double clearance_m) noexcept {
  BodyStates bodies;
  phasesync::forward_kinematics(model, root, q, JointVector::Zero().eval(), bodies);
  const double sole = std::min(
      phasesync::foot_sole_height_m(model, bodies[phasesync::index(phasesync::Body::LeftFoot)]),
      phasesync::foot_sole_height_m(model, bodies[phasesync::index(phasesync::Body::RightFoot)]));
  root.z_m += clearance_m - sole;
  return root;
}

InitialState initial_state_from_reference(const Model& model,
                                          const phasesync::ReferenceFrame<double>& frame,
                                          bool put_on_ground, double clearance_m) {
  InitialState s;
  s.root = root_state_from_torso(frame.bodies[0]);
  s.q = frame.joint_position_rad;
  s.qd = frame.joint_velocity_radps;
  if (put_on_ground) s.root = place_on_ground(model, s.root, s.q, clearance_m);
  return s;
}

// -------------------------------------------------------------------------------------------------

struct ExoSim::Impl {
  SimConfig cfg;
  Rng rng;

  // Bullet objects. The collision configuration (memory pools) lives as long as the simulator;
  // everything else is rebuilt at every reset so that no cache survives from one episode to the
  // next.
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::unique_ptr<btCollisionObject> ground;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;

  // Episode.
  EpisodeParameters episode;
  std::array<Vec3, kNumBodies> com_m{};  // realized COM offsets in the body frames
  double time_s = 0.0;
  long steps = 0;
  JointVector capability = JointVector::Ones();
  Vec3 pending_push_Ns = Vec3::Zero();
  double next_random_push_s = 0.0;
  double harness_x_anchor_m = 0.0;
  FallStatus fall;
  StepRecord record;
  std::array<FootContact, 2> feet{};
  std::array<SensorReading, kMaxSensingDelaySteps + 1> sensor_ring{};
  int sensor_head = 0;

  explicit Impl(const SimConfig& c) : cfg(c), rng(c.seed) {
    collision_config = std::make_unique<btDefaultCollisionConfiguration>();
    record.commanded_torque_Nm.fill(JointVector::Zero());
    record.torque_Nm.fill(JointVector::Zero());
    record.position_rad.fill(JointVector::Zero());
    record.velocity_radps.fill(JointVector::Zero());
  }
  ~Impl() { destroy_world(); }

  void destroy_world() {
    if (world) {
      for (auto& c : limits) world->removeMultiBodyConstraint(c.get());
      for (auto& c : colliders) world->removeCollisionObject(c.get());
      if (ground) world->removeCollisionObject(ground.get());
      if (body) world->removeMultiBody(body.get());
    }
    limits.clear();
    colliders.clear();
    ground.reset();
    body.reset();
    world.reset();
    solver.reset();
    broadphase.reset();
    dispatcher.reset();
    shapes.clear();
  }

  template <typename Shape, typename... Args>
  Shape* make_shape(Args&&... args) {
    auto s = std::make_unique<Shape>(std::forward<Args>(args)...);
    Shape* raw = s.get();
    shapes.push_back(std::move(s));
    return raw;
  }

  // Collision shape of a body in its Bullet (COM-centred) link frame.
  btCollisionShape* body_shape(int b) {
    const Model& m = cfg.model;
    const auto& seg = m.segments[static_cast<std::size_t>(b)];
    auto* compound = make_shape<btCompoundShape>();
    if (is_foot_body(b)) {
      auto* pad = make_shape<btSphereShape>(m.pad_radius_m);
      for (int p = 0; p < kPadsPerFoot; ++p) {
        btTransform t;
        t.setIdentity();
        t.setOrigin(to_bt(m.pad_center_in_foot(p) - com_m[static_cast<std::size_t>(b)]));
        compound->addChildShape(t, pad);
      }
    } else {
      // The box is centred on the nominal COM; a randomized COM leaves the box in place.
      auto* box = make_shape<btBoxShape>(to_bt(0.5 * seg.box_size_m));
      btTransform t;
      t.setIdentity();
      t.setOrigin(to_bt(seg.com_m - com_m[static_cast<std::size_t>(b)]));
      compound->addChildShape(t, box);
    }
    return compound;
  }

  void add_collider(int link, btCollisionShape* shape, int group, int mask) {
    auto col = std::make_unique<btMultiBodyLinkCollider>(body.get(), link);
    col->setCollisionShape(shape);
    // Bullet multiplies the two bodies' coefficients: the robot carries 1, the ground the value.
    col->setFriction(1.0);
    col->setRestitution(1.0);
    btTransform tr;
    tr.setIdentity();
    col->setWorldTransform(tr);
    world->addCollisionObject(col.get(), group, mask);
    body->getLink(link).m_collider = col.get();
    colliders.push_back(std::move(col));
  }

  void build_world() {
    destroy_world();
    const Model& m = cfg.model;
    dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btMultiBodyConstraintSolver>();
    world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                       solver.get(), collision_config.get());
    world->setGravity(btVector3(0, 0, -kGravity));
    world->getSolverInfo().m_numIterations = std::max(1, cfg.solver_iterations);

    // Ground: the plane z = 0.
    auto* plane = make_shape<btStaticPlaneShape>(btVector3(0, 0, 1), 0.0);
    ground = std::make_unique<btCollisionObject>();
    ground->setCollisionShape(plane);
    ground->setFriction(episode.coulomb_friction);
    ground->setRestitution(episode.restitution);
    world->addCollisionObject(ground.get(), kGroupGround, kGroupRobot);

    // Multibody: fixed base at the world origin, no base collider.
    body = std::make_unique<btMultiBody>(kNumLinks, 0.0, btVector3(0, 0, 0), true, false);
    body->setBasePos(btVector3(0, 0, 0));
    body->setWorldToBaseRot(btQuaternion(0, 0, 0, 1));
    const btQuaternion identity(0, 0, 0, 1);
    const btVector3 zero(0, 0, 0);
    const btVector3 virtual_inertia(kVirtualInertia, kVirtualInertia, kVirtualInertia);
    body->setupPrismatic(kLinkX, kVirtualMassKg, virtual_inertia, -1, identity, btVector3(1, 0, 0),
                         zero, zero, true);
    body->setupPrismatic(kLinkZ, kVirtualMassKg, virtual_inertia, kLinkX, identity,
                         btVector3(0, 0, 1), zero, zero, true);
    const auto& torso = m.segments[0];
    body->setupRevolute(kLinkTorso, torso.mass_kg, to_bt_diag(torso.principal_inertia_kgm2), kLinkZ,
                        identity, btVector3(0, 1, 0), zero, to_bt(com_m[0]), true);
    for (int j = 0; j < kNumJoints; ++j) {
      const int child = phasesync::joint_child_body(j);
      const int parent = phasesync::body_parent(child);
      const auto& seg = m.segments[static_cast<std::size_t>(child)];
      const btVector3 axis(0, phasesync::joint_axis_sign(j), 0);
      // Pivot relative to the parent COM in the parent frame; child COM relative to the pivot.
      const Vec3 parent_com_to_pivot =
          m.joint_origin_in_parent(j) - com_m[static_cast<std::size_t>(parent)];
      body->setupRevolute(link_of_joint(j), seg.mass_kg, to_bt_diag(seg.principal_inertia_kgm2),
                          link_of_body(parent), identity, axis, to_bt(parent_com_to_pivot),
                          to_bt(com_m[static_cast<std::size_t>(child)]), true);
    }
    body->finalizeMultiDof();
    // Bullet defaults that would change the model: 0.04 linear/angular damping, sleeping,
    // self-collision (the legs never touch each other in the sagittal model).
    body->setLinearDamping(0.0);
    body->setAngularDamping(0.0);
    body->setCanSleep(false);
    body->setHasSelfCollision(false);
    world->addMultiBody(body.get());

    // Colliders on every link: joint limits are ignored by Bullet on links without one.
    auto* virtual_shape = make_shape<btSphereShape>(kVirtualColliderRadius);
    add_collider(kLinkX, virtual_shape, kGroupVirtual, 0);
    add_collider(kLinkZ, virtual_shape, kGroupVirtual, 0);
    for (int b = 0; b < kNumBodies; ++b)
      add_collider(link_of_body(b), body_shape(b), kGroupRobot, kGroupGround);

    for (int j = 0; j < kNumJoints; ++j) {
      auto c = std::make_unique<btMultiBodyJointLimitConstraint>(
          body.get(), link_of_joint(j), m.joint_lower_rad[j], m.joint_upper_rad[j]);
      world->addMultiBodyConstraint(c.get());
      limits.push_back(std::move(c));
    }
  }

  void set_state(const RootState& root, const JointVector& q, const JointVector& qd) {
    body->setJointPos(kLinkX, root.x_m);
    body->setJointPos(kLinkZ, root.z_m);
    body->setJointPos(kLinkTorso, root.pitch_rad);
    body->setJointVel(kLinkX, root.x_velocity_mps);
    body->setJointVel(kLinkZ, root.z_velocity_mps);
    body->setJointVel(kLinkTorso, root.pitch_velocity_radps);
    for (int j = 0; j < kNumJoints; ++j) {
      body->setJointPos(link_of_joint(j), q[j]);
      body->setJointVel(link_of_joint(j), qd[j]);
    }
    body->forwardKinematics(scratch_q, scratch_m);
    body->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  }

  void sample_episode() {
    const DomainRandomization& dr = cfg.randomization;
    EpisodeParameters e;
    e.static_friction = e.dynamic_friction = cfg.ground.friction;
    e.restitution = cfg.ground.restitution;
    if (dr.friction) {
      e.static_friction = rng.uniform(dr.static_friction_min, dr.static_friction_max);
      e.dynamic_friction = rng.uniform(dr.dynamic_friction_min, dr.dynamic_friction_max);
    }
    e.coulomb_friction = std::min(e.static_friction, e.dynamic_friction);
    if (dr.restitution) e.restitution = rng.uniform(dr.restitution_min, dr.restitution_max);
    if (dr.torso_com_offset)
      for (int a = 0; a < 3; ++a)
        e.torso_com_offset_m[a] =
            rng.uniform(-dr.torso_com_offset_max_m[a], dr.torso_com_offset_max_m[a]);
    if (dr.motor_zero_offset)
      for (int j = 0; j < kNumJoints; ++j)
        e.motor_zero_offset_rad[j] =
            rng.uniform(-dr.motor_zero_offset_max_rad, dr.motor_zero_offset_max_rad);
    if (dr.encoder_bias)
      for (int j = 0; j < kNumJoints; ++j)
        e.encoder_bias_rad[j] = rng.uniform(-dr.encoder_bias_max_rad, dr.encoder_bias_max_rad);
    if (dr.imu_bias) {
      e.imu_pitch_bias_rad = rng.uniform(-dr.imu_pitch_bias_max_rad, dr.imu_pitch_bias_max_rad);
      for (int a = 0; a < 3; ++a)
        e.gyro_bias_radps[a] = rng.uniform(-dr.gyro_bias_max_radps, dr.gyro_bias_max_radps);
    }
    if (dr.sensing_delay)
      e.sensing_delay_steps =
          rng.uniform_int(0, std::clamp(dr.sensing_delay_max_steps, 0, kMaxSensingDelaySteps));
    next_random_push_s =
        dr.pushes ? rng.uniform(dr.push_interval_min_s, dr.push_interval_max_s) : 0.0;
    episode = e;
    for (int b = 0; b < kNumBodies; ++b)
      com_m[static_cast<std::size_t>(b)] = cfg.model.segments[static_cast<std::size_t>(b)].com_m;
    com_m[0] += e.torso_com_offset_m;
  }

  // ---- state
  // -------------------------------------------------------------------------------------
  JointVector q() const {
    JointVector v;
    for (int j = 0; j < kNumJoints; ++j) v[j] = body->getJointPos(link_of_joint(j));
    return v;
  }
  JointVector qd() const {
    JointVector v;
    for (int j = 0; j < kNumJoints; ++j) v[j] = body->getJointVel(link_of_joint(j));
    return v;
  }
  RootState root() const {
    RootState r;
    r.x_m = body->getJointPos(kLinkX);
    r.z_m = body->getJointPos(kLinkZ);
    r.pitch_rad = body->getJointPos(kLinkTorso);
    r.x_velocity_mps = body->getJointVel(kLinkX);
    r.z_velocity_mps = body->getJointVel(kLinkZ);
    r.pitch_velocity_radps = body->getJointVel(kLinkTorso);
    return r;
  }

  BodyStates bodies() const {
    std::array<btVector3, kNumLinks + 1> omega;
    std::array<btVector3, kNumLinks + 1> vel;
    body->compTreeLinkVelocities(omega.data(), vel.data());  // link (COM) frames
    BodyStates out;
    for (int b = 0; b < kNumBodies; ++b) {
      const int link = link_of_body(b);
      const Vec3& com = com_m[static_cast<std::size_t>(b)];
      const btMatrix3x3 basis = body->localFrameToWorld(link, btMatrix3x3::getIdentity());
      Eigen::Matrix3d r;
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) r(i, k) = basis[i][k];
      const Vec3 com_world = to_eigen(body->localPosToWorld(link, btVector3(0, 0, 0)));
      const Vec3 w = r * to_eigen(omega[static_cast<std::size_t>(link + 1)]);
      const Vec3 v_com = r * to_eigen(vel[static_cast<std::size_t>(link + 1)]);
      BodyState& s = out[static_cast<std::size_t>(b)];
      const Vec3 com_to_origin = -(r * com);
      s.position_m = com_world + com_to_origin;
      s.orientation = Quat(r).normalized();
      s.linear_velocity_mps = v_com + w.cross(com_to_origin);
      s.angular_velocity_radps = w;
    }
    return out;
  }

  // ---- per substep
  // -------------------------------------------------------------------------------
  // Speculative joint stops. Bullet's limit constraint creates its row only once a stop has been
  // passed, so a joint arriving at speed w overshoots by up to w h (0.1 rad for an ankle at no-load
  // speed) before the limit acts. Moving the bound the constraint sees towards the joint by this
  // substep's travel w h makes the row act in the step that would cross the stop; at rest the bound
  // is the true stop.
  void update_joint_stops(const JointVector& qdj) {
    const Model& m = cfg.model;
    for (int j = 0; j < kNumJoints; ++j) {
      auto& c = *limits[static_cast<std::size_t>(j)];
      c.setLowerBound(m.joint_lower_rad[j] + std::max(0.0, -qdj[j]) * kPhysicsDt);
      c.setUpperBound(m.joint_upper_rad[j] - std::max(0.0, qdj[j]) * kPhysicsDt);
    }
  }

  void apply_harness() {
    const HarnessConfig& h = cfg.harness;
    if (!h.enabled) return;
    const RootState r = root();
    const double weight = cfg.model.total_mass_kg() * kGravity;
    const double height = h.height_m ? *h.height_m : standing_height_m(cfg.model);
    const double fx = h.fore_aft_stiffness_N_per_m * (harness_x_anchor_m - r.x_m) -
                      h.fore_aft_damping_Ns_per_m * r.x_velocity_mps;
    const double fz = h.weight_support_fraction * weight +
                      h.vertical_stiffness_N_per_m * (height - r.z_m) -
                      h.vertical_damping_Ns_per_m * r.z_velocity_mps;
    const double tp = h.pitch_stiffness_Nm_per_rad * (h.pitch_target_rad - r.pitch_rad) -
                      h.pitch_damping_Nms_per_rad * r.pitch_velocity_radps;
    // The virtual joints are world-aligned at the torso frame origin, so their generalized forces
    // are exactly a world force on that point and a pitch torque on the torso.
    body->addJointTorque(kLinkX, fx);
    body->addJointTorque(kLinkZ, fz);
    body->addJointTorque(kLinkTorso, tp);
  }

  void substep(int k, const JointVector& q_des, const Vec3& push_force_N) {
    const JointVector qj = q();
    const JointVector qdj = qd();
    const JointVector q_motor = qj + episode.motor_zero_offset_rad;
    const JointVector tau_cmd = pd_torques(cfg.gains, q_des, q_motor, qdj);
    const JointVector tau = clip_joint_torques(cfg.model, tau_cmd, qdj, capability);
    for (int j = 0; j < kNumJoints; ++j) body->addJointTorque(link_of_joint(j), tau[j]);
    update_joint_stops(qdj);
    apply_harness();
    if (!push_force_N.isZero()) body->addLinkForce(kLinkTorso, to_bt(push_force_N));
    world->stepSimulation(kPhysicsDt, 0, kPhysicsDt);
    time_s += kPhysicsDt;

    const auto ks = static_cast<std::size_t>(k);
    record.commanded_torque_Nm[ks] = tau_cmd;
    record.torque_Nm[ks] = tau;
    record.position_rad[ks] = qj;
    record.velocity_radps[ks] = qdj;
    scan_contacts();
    record.foot_normal_force_N[ks] = {feet[0].normal_force_N, feet[1].normal_force_N};
    check_falls();
  }

  void scan_contacts() {
    feet = {};
    const int n = dispatcher->getNumManifolds();
    for (int i = 0; i < n; ++i) {
      const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(i);
      const auto* a = btMultiBodyLinkCollider::upcast(man->getBody0());
      const auto* b = btMultiBodyLinkCollider::upcast(man->getBody1());
      const btMultiBodyLinkCollider* link = a ? a : b;
      if (!link || (a && b)) continue;  // robot-ground pairs only
      const int bi = body_of_link(link->m_link);
      if (bi < 0) continue;
      for (int p = 0; p < man->getNumContacts(); ++p) {
        const btManifoldPoint& pt = man->getContactPoint(p);
        const double impulse = pt.getAppliedImpulse();
        const bool touching = pt.getDistance() <= 0.0 || impulse > 0.0;
        if (!touching) continue;
        if (is_foot_body(bi)) {
          FootContact& f = feet[bi == phasesync::index(phasesync::Body::LeftFoot) ? 0 : 1];
          f.normal_force_N += impulse / kPhysicsDt;
          if (impulse > 0.0) {
            f.in_contact = true;
            ++f.pads_in_contact;
          }
        } else if (cfg.falls.non_foot_contact && !fall.fallen) {
          fall = {true, FallReason::NonFootContact, time_s, bi};
        }
      }
    }
  }

  void check_falls() {
    if (fall.fallen) return;
    const RootState r = root();
    if (r.z_m < cfg.falls.min_torso_height_m)
      fall = {true, FallReason::TorsoTooLow, time_s, phasesync::index(phasesync::Body::Torso)};
    else if (std::abs(r.pitch_rad) > cfg.falls.max_abs_pitch_rad)
      fall = {true, FallReason::PitchLimit, time_s, phasesync::index(phasesync::Body::Torso)};
  }

  // ---- sensors
  // -----------------------------------------------------------------------------------
  SensorReading make_reading() {
    const DomainRandomization& dr = cfg.randomization;
    SensorReading s;
    s.time_s = time_s;
    s.joint_position_rad = q() + episode.encoder_bias_rad;
    s.joint_velocity_radps = qd();
    if (dr.encoder_noise)
      for (int j = 0; j < kNumJoints; ++j) {
        s.joint_position_rad[j] += rng.normal(dr.encoder_position_noise_rad);
        s.joint_velocity_radps[j] += rng.normal(dr.encoder_velocity_noise_radps);
      }
    const BodyState torso = bodies()[0];
    double pitch_error = episode.imu_pitch_bias_rad;
    Vec3 gyro =
        torso.orientation.conjugate() * torso.angular_velocity_radps + episode.gyro_bias_radps;
    if (dr.imu_noise) {
      pitch_error += rng.normal(dr.imu_pitch_noise_rad);
      for (int a = 0; a < 3; ++a) gyro[a] += rng.normal(dr.gyro_noise_radps);
    }
    s.imu_orientation = (torso.orientation * phasesync::pitch_quaternion(pitch_error)).normalized();
    s.imu_angular_velocity_radps = gyro;
    return s;
  }

  void push_reading() {
    sensor_head = (sensor_head + 1) % static_cast<int>(sensor_ring.size());
    sensor_ring[static_cast<std::size_t>(sensor_head)] = make_reading();
  }

  const SensorReading& delayed_reading() const {
    const int n = static_cast<int>(sensor_ring.size());
    const int i = ((sensor_head - episode.sensing_delay_steps) % n + n) % n;
    return sensor_ring[static_cast<std::size_t>(i)];
  }
};

// -------------------------------------------------------------------------------------------------

ExoSim::ExoSim(const SimConfig& config) : impl_(std::make_unique<Impl>(config)) {
  reset_standing();
}
ExoSim::~ExoSim() = default;
ExoSim::ExoSim(ExoSim&&) noexcept = default;
ExoSim& ExoSim::operator=(ExoSim&&) noexcept = default;

const SimConfig& ExoSim::config() const noexcept {
  return impl_->cfg;
}
const Model& ExoSim::model() const noexcept {
  return impl_->cfg.model;
}

void ExoSim::seed(std::uint64_t seed) noexcept {
  impl_->rng.reseed(seed);
}

void ExoSim::reset(const RootState& root, const JointVector& q, const JointVector& qd) {
  Impl& s = *impl_;
  s.sample_episode();
  s.build_world();
  s.set_state(root, q, qd);
  s.time_s = 0.0;
  s.steps = 0;
  s.capability = JointVector::Ones();
  s.pending_push_Ns.setZero();
  s.harness_x_anchor_m = root.x_m;
  s.fall = FallStatus{};
  s.feet = {};
  s.record.q_des = q;
  s.scan_contacts();
  s.check_falls();
  // The ring starts full of the initial reading, so a delayed sensor is defined from step 0.
  const SensorReading first = s.make_reading();
  s.sensor_ring.fill(first);
  s.sensor_head = 0;
}

void ExoSim::reset_standing() {
  const Model& m = impl_->cfg.model;
  RootState root;
  root = place_on_ground(m, root, m.neutral_pose_rad);
  reset(root, m.neutral_pose_rad, JointVector::Zero());
}

void ExoSim::step(const JointVector& q_des) {
  Impl& s = *impl_;
  const DomainRandomization& dr = s.cfg.randomization;
  if (dr.pushes && s.time_s >= s.next_random_push_s) {
    s.pending_push_Ns +=
        Vec3(s.rng.uniform(-dr.push_impulse_max_x_Ns, dr.push_impulse_max_x_Ns), 0.0,
             s.rng.uniform(-dr.push_impulse_max_z_Ns, dr.push_impulse_max_z_Ns));
    s.next_random_push_s += s.rng.uniform(dr.push_interval_min_s, dr.push_interval_max_s);
  }
  const Vec3 push_force = s.pending_push_Ns / kControlDt;
  s.pending_push_Ns.setZero();
  s.record.q_des = q_des;
  for (int k = 0; k < kSubsteps; ++k) s.substep(k, q_des, push_force);
  ++s.steps;
  s.push_reading();
}

void ExoSim::set_torque_capability(const JointVector& scale) noexcept {
  impl_->capability = scale.cwiseMax(0.0).cwiseMin(1.0);
}
const JointVector& ExoSim::torque_capability() const noexcept {
  return impl_->capability;
}
void ExoSim::apply_push(const Vec3& impulse_Ns) noexcept {
  impl_->pending_push_Ns += impulse_Ns;
}
void ExoSim::set_harness(const HarnessConfig& harness) noexcept {
  impl_->cfg.harness = harness;
}

double ExoSim::time_s() const noexcept {
  return impl_->time_s;
}
long ExoSim::step_count() const noexcept {
  return impl_->steps;
}
JointVector ExoSim::joint_positions() const {
  return impl_->q();
}
JointVector ExoSim::joint_velocities() const {
  return impl_->qd();
}
RootState ExoSim::root_state() const {
  return impl_->root();
}
BodyStates ExoSim::body_states() const {
  return impl_->bodies();
}
BodyState ExoSim::torso_state() const {
  return impl_->bodies()[0];
}
Quat ExoSim::imu_orientation() const {
  return torso_state().orientation;
}
Vec3 ExoSim::imu_angular_velocity() const {
  const BodyState t = torso_state();
  return t.orientation.conjugate() * t.angular_velocity_radps;
}
std::array<FootContact, 2> ExoSim::foot_contacts() const noexcept {
  return impl_->feet;
}
const FallStatus& ExoSim::fall_status() const noexcept {
  return impl_->fall;
}
const StepRecord& ExoSim::last_step() const noexcept {
  return impl_->record;
}
const EpisodeParameters& ExoSim::episode_parameters() const noexcept {
  return impl_->episode;
}
const SensorReading& ExoSim::sensors() const noexcept {
  return impl_->delayed_reading();
}

std::array<double, kNumBodies> ExoSim::bullet_body_masses() const {
  std::array<double, kNumBodies> m{};
  for (int b = 0; b < kNumBodies; ++b)
    m[static_cast<std::size_t>(b)] = impl_->body->getLinkMass(link_of_body(b));
  return m;
}
double ExoSim::bullet_virtual_mass_kg() const {
  return impl_->body->getLinkMass(kLinkX) + impl_->body->getLinkMass(kLinkZ);
}

JointVector ExoSim::effective_joint_inertia() const {
  const btMultiBody& mb = *impl_->body;
  const int n = 6 + mb.getNumDofs();
  std::vector<btScalar> force(static_cast<std::size_t>(n), 0.0);
  std::vector<btScalar> accel(static_cast<std::size_t>(n), 0.0);
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  JointVector inertia;
  for (int j = 0; j < kNumJoints; ++j) {
    const int dof = 6 + mb.getLink(link_of_joint(j)).m_dofOffset;
    std::fill(force.begin(), force.end(), 0.0);
    force[static_cast<std::size_t>(dof)] = 1.0;
    mb.calcAccelerationDeltasMultiDof(force.data(), accel.data(), scratch_r, scratch_v);
    inertia[j] = 1.0 / accel[static_cast<std::size_t>(dof)];
  }
  return inertia;
}

}  // namespace phasesync_sim
