// The simulator's batched training environment (sim/include/phasesync_sim/training/walk_env.hpp)
// for Python: phasesync._core.WalkEnv, wrapped Gymnasium-style by phasesync.env.WalkEnv
// (docs/python.md, "Environment").
#include <memory>
#include <stdexcept>
#include <string>

#include "common.hpp"
#include "phasesync_sim/common/paper_bank.hpp"
#include "phasesync_sim/physics/engine.hpp"
#include "phasesync_sim/training/walk_env.hpp"

namespace phasesync_python {

namespace {

using phasesync_sim::WalkEnvConfig;

phasesync::RateRule rule_from_name(const std::string& name) {
  if (name == "FC") return phasesync::RateRule::FixedClock;
  if (name == "HCA") return phasesync::RateRule::HumanClockAnchored;
  throw py::value_error("rule: '" + name + "' is not FC or HCA (the training rules)");
}

class CoreWalkEnv {
 public:
  CoreWalkEnv(int num_envs, int num_threads, std::uint64_t seed, bool harness, bool randomize,
              const std::string& rule, double episode_length_s, double action_clip,
              const std::string& curriculum, double curriculum_progress, py::object fixed_start,
              bool early_termination, const std::string& engine) {
    bank_ = phasesync_sim::build_paper_bank();
    WalkEnvConfig c;
    c.num_envs = num_envs;
    c.num_threads = num_threads;
    c.seed = seed;
    c.sim = randomize ? phasesync_sim::training_sim_config() : phasesync_sim::SimConfig{};
    c.sim.harness.enabled = harness;
    const auto parsed_engine = phasesync_sim::parse_engine(engine);
    if (!parsed_engine) throw py::value_error("engine: '" + engine + "' is not bullet or mujoco");
    if (!phasesync_sim::engine_available(*parsed_engine))
      throw py::value_error("engine: " + engine +
                            " is not in this build (configure with -DPHASESYNC_WITH_MUJOCO=ON)");
    c.sim.engine = *parsed_engine;
    c.rule = rule_from_name(rule);
    c.episode_length_s = episode_length_s;
    c.action_clip = action_clip;
    if (!early_termination) {  // time limits only: the reference run of the final-obs tests
      c.termination.on_fall = false;
      c.termination.max_body_position_error_m = 0;
      c.termination.max_torso_height_error_m = 0;
    }
    if (curriculum == "WFC") {
      c.curriculum.kind = phasesync_sim::Curriculum::Wfc;
    } else if (curriculum == "ACC") {
      c.curriculum.kind = phasesync_sim::Curriculum::Acc;
    } else {
      throw py::value_error("curriculum: '" + curriculum + "' is not WFC or ACC");
    }
    if (!fixed_start.is_none()) {
      const auto t = fixed_start.cast<std::tuple<double, double, int>>();
      c.use_fixed_start = true;
      c.fixed_start.start_phase_cycles = std::get<0>(t);
      c.fixed_start.cadence_scale = std::get<1>(t);
      c.fixed_start.variant = std::get<2>(t);
    }
    const phasesync::MotionBankView<double> view = bank_->view();
    try {
      env_ = std::make_unique<phasesync_sim::WalkEnv>(c, &view);
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
    env_->set_curriculum_progress(curriculum_progress);
  }

  int num_envs() const { return env_->num_envs(); }

  py::tuple reset() {
    {
      py::gil_scoped_release release;
      env_->reset_all();
    }
    return py::make_tuple(env_->actor_obs(), info());
  }

  py::tuple step(const Eigen::MatrixXd& actions) {
    if (actions.rows() != num_envs() || actions.cols() != phasesync_sim::WalkEnv::kActionDim) {
      throw py::value_error("actions: expected shape (" + std::to_string(num_envs()) + ", 6)");
    }
    {
      py::gil_scoped_release release;
      env_->step(actions);
    }
    const Eigen::VectorXi& done = env_->dones();
    const Eigen::VectorXi& trunc = env_->truncated();
    py::array_t<bool> terminated(num_envs()), truncated(num_envs());
    for (int i = 0; i < num_envs(); ++i) {
      terminated.mutable_data()[i] = done[i] != 0 && trunc[i] == 0;
      truncated.mutable_data()[i] = trunc[i] != 0;
    }
    py::dict extra = info();
    extra["reward_terms"] = env_->reward_terms();
    extra["final_obs"] = env_->final_actor_obs();
    extra["final_critic_obs"] = env_->final_critic_obs();
    extra["end_reason"] = env_->end_reasons();
    return py::make_tuple(env_->actor_obs(), env_->rewards(), terminated, truncated, extra);
  }

  py::dict info() const {
    py::dict d;
    d["critic_obs"] = env_->critic_obs();
    d["episode_steps"] = env_->episode_steps();
    return d;
  }

  // The true state of one environment's robot (for tests and analysis).
  py::dict robot_state(int env) const {
    if (env < 0 || env >= num_envs()) throw py::index_error("env out of range");
    const phasesync_sim::ExoSim& s = env_->sim(env);
    const phasesync_sim::RootState root = s.root_state();
    py::dict d;
    d["joint_position_rad"] = phasesync::JointVector<double>(s.joint_positions());
    d["joint_velocity_radps"] = phasesync::JointVector<double>(s.joint_velocities());
    d["torso_x_m"] = root.x_m;
    d["torso_z_m"] = root.z_m;
    d["torso_pitch_rad"] = root.pitch_rad;
    d["fallen"] = s.fallen();
    return d;
  }

  void set_curriculum_progress(double p) { env_->set_curriculum_progress(p); }
  double episode_cadence(int env) const { return env_->episode_cadence(env); }
  int episode_variant(int env) const { return env_->episode_variant(env); }

 private:
  std::unique_ptr<phasesync::PaperMotionBank<double>> bank_;
  std::unique_ptr<phasesync_sim::WalkEnv> env_;
};

}  // namespace

void bind_sim(py::module_& m) {
  py::class_<CoreWalkEnv>(m, "CoreWalkEnv",
                          "The simulator's batched WalkEnv (use phasesync.env.WalkEnv).")
      .def(py::init<int, int, std::uint64_t, bool, bool, const std::string&, double, double,
                    const std::string&, double, py::object, bool, const std::string&>(),
           py::arg("num_envs"), py::arg("num_threads"), py::arg("seed"), py::arg("harness"),
           py::arg("randomize"), py::arg("rule"), py::arg("episode_length_s"),
           py::arg("action_clip"), py::arg("curriculum"), py::arg("curriculum_progress"),
           py::arg("fixed_start"), py::arg("early_termination") = true,
           py::arg("engine") = "bullet")
      .def_property_readonly("num_envs", &CoreWalkEnv::num_envs)
      .def("reset", &CoreWalkEnv::reset)
      .def("step", &CoreWalkEnv::step, py::arg("actions"))
      .def("robot_state", &CoreWalkEnv::robot_state, py::arg("env"))
      .def("set_curriculum_progress", &CoreWalkEnv::set_curriculum_progress)
      .def("episode_cadence", &CoreWalkEnv::episode_cadence)
      .def("episode_variant", &CoreWalkEnv::episode_variant);
  py::list names;
  for (int k = 0; k < phasesync_sim::kNumRewardTerms; ++k) {
    names.append(phasesync_sim::reward_term_name(k));
  }
  m.attr("REWARD_TERM_NAMES") = py::tuple(names);
  // The engines of this build, for WalkEnv(engine=...) (docs/engines.md).
  py::list engines;
  for (const phasesync_sim::Engine e : phasesync_sim::kEngines) {
    if (phasesync_sim::engine_available(e)) engines.append(phasesync_sim::engine_name(e));
  }
  m.attr("ENGINES") = py::tuple(engines);
}

}  // namespace phasesync_python
