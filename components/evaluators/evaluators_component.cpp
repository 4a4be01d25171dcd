// The evaluators, components that measure a run while it runs (docs/evaluation.md):
// ocp.eval.Popup, the pop-up missions' measures (popup_evaluator.hpp), ocp.eval.Pursuit, the
// pursuit mission's (pursuit_evaluator.hpp), and ocp.eval.Derivatives, the aerodynamic model
// estimation's (derivatives_evaluator.hpp), and ocp.eval.Settling, the failure estimation's
// (settling_evaluator.hpp). Each reads the truth and
// what the algorithms publish, publishes its measures on a topic and, at the end, writes them
// to <instance>.summary.yaml in the run's output directory. README.md has ports and parameters.
#include "derivatives_evaluator.hpp"
#include "popup_evaluator.hpp"
#include "pursuit_evaluator.hpp"
#include "settling_evaluator.hpp"
#include "summary.hpp"

#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/control_traits.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/evaluation_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <algorithm>
#include <exception>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace ocp::eval {

namespace {

msg::Measures to_message(const std::string& evaluator, const std::vector<std::pair<std::string, double>>& list) {
  msg::Measures m;
  m.evaluator(evaluator);
  for (const auto& [name, value] : list) {
    m.names().push_back(name);
    m.values().push_back(value);
  }
  return m;
}

}  // namespace

/// What every evaluator does with its measures: publish them at its task's rate and, at the
/// end of the run, take what was delivered after its last task, finish and write the summary.
class EvaluatorComponent : public Component {
 public:
  void stop() override {
    take_inputs();
    finish();
    const std::string path = ctx_.output_path("summary.yaml");
    if (path.empty()) return;
    try {
      write_summary(path, type_, ctx_.deployment_name(), measures());
    } catch (const std::exception& e) {
      ctx_.log().error("{}", e.what());
    }
  }

 protected:
  EvaluatorComponent(ComponentContext& ctx, const char* type)
      : ctx_(ctx), type_(type),
        measures_(ctx.output<msg::Measures>("measures", {.description = "the measures so far (names and values, NaN: not measured yet)"})) {}
  void declare_task(ComponentContext& ctx) {
    ctx.periodic("evaluate", this, &EvaluatorComponent::evaluate, {.default_rate_hz = 10.0, .description = "takes what arrived, updates and publishes the measures"});
  }
  virtual void take_inputs() = 0;
  virtual void finish() {}
  virtual std::vector<std::pair<std::string, double>> measures() const = 0;

  ComponentContext ctx_;

 private:
  void evaluate(const Tick&) {
    take_inputs();
    msg::Measures m = to_message(type_, measures());
    measures_.publish(m);
  }

  const char* type_;
  Output<msg::Measures> measures_;
};

class PopupComponent final : public EvaluatorComponent {
 public:
  static constexpr const char* kType = "ocp.eval.Popup";

  explicit PopupComponent(ComponentContext& ctx)
      : EvaluatorComponent(ctx, kType),
        state_(ctx.input<msg::VehicleState>("state", {.policy = InputPolicy::kQueue, .depth = 1024, .description = "the true vehicle state at every simulated step (the simulator's)"})),
        obstacles_(ctx.input<msg::Obstacles>("obstacles", {.policy = InputPolicy::kQueue, .depth = 256, .description = "the obstacle map (the ground station's); the first non-empty one is the pop-up"})),
        set_(ctx.input<msg::EllipsoidalSet>("set", {.policy = InputPolicy::kQueue, .depth = 256, .required = false, .description = "the SR-ESMF's sets, judged against the truth at their state times"})),
        command_(ctx.input<msg::ControlSurfaces>("command", {.policy = InputPolicy::kQueue, .depth = 1024, .required = false, .description = "the surfaces commanded to the plant (the flight computer's output): the peak aileron"})),
        status_(ctx.input<msg::NmpcStatus>("nmpc_status", {.policy = InputPolicy::kQueue, .depth = 256, .required = false, .description = "the NMPC's status per cycle"})) {
    PopupEvaluatorParams p;
    ctx.params("", p);
    evaluator_.emplace(p);
    declare_task(ctx);
  }

 private:
  std::vector<std::pair<std::string, double>> measures() const override { return evaluator_->measures().list(); }

  void take_inputs() override {
    for (const auto& o : obstacles_.take()) {
      std::vector<Cylinder> list;
      for (const auto& c : o.obstacles())
        list.push_back({c.center_m()[0], c.center_m()[1], c.velocity_mps()[0], c.velocity_mps()[1], c.radius_m()});
      evaluator_->add_obstacles(o.header().stamp_ns(), std::move(list));
    }
    for (const auto& s : state_.take()) evaluator_->add_truth(s.header().stamp_ns(), aircraft_io::to_state(s));
    for (const auto& m : set_.take()) {
      if (m.model() != msg::kModelAircraft || m.center().size() != aircraft::kNumStates) continue;
      AircraftState c;
      for (int i = 0; i < aircraft::kNumStates; ++i) c(i) = m.center()[static_cast<std::size_t>(i)];
      AircraftSqrtShape L = AircraftSqrtShape::Zero();
      std::size_t k = 0;
      for (int i = 0; i < aircraft::kNumStates; ++i)
        for (int j = 0; j <= i && k < m.sqrt_shape().size(); ++j) L(i, j) = m.sqrt_shape()[k++];
      evaluator_->add_set(m.state_time_ns(), m.status(), (m.status() & msg::kSetInvalid) != 0, c, L,
                          {m.position_box_center_m()[0], m.position_box_center_m()[1]},
                          {m.position_box_half_width_m()[0], m.position_box_half_width_m()[1]});
    }
    for (const auto& c : command_.take()) evaluator_->add_aileron_command(c.header().stamp_ns(), c.aileron_rad());
    for (const auto& s : status_.take())
      evaluator_->add_nmpc_status((s.flags() & msg::kNmpcFeasible) != 0, (s.flags() & msg::kNmpcFallback) != 0,
                                  (s.flags() & msg::kNmpcBudget) != 0, (s.flags() & msg::kNmpcContractionMet) != 0);
  }

  Input<msg::VehicleState> state_;
  Input<msg::Obstacles> obstacles_;
  Input<msg::EllipsoidalSet> set_;
  Input<msg::ControlSurfaces> command_;
  Input<msg::NmpcStatus> status_;
  std::optional<PopupEvaluator> evaluator_;
};

class PursuitComponent final : public EvaluatorComponent {
 public:
  static constexpr const char* kType = "ocp.eval.Pursuit";

  explicit PursuitComponent(ComponentContext& ctx)
      : EvaluatorComponent(ctx, kType),
        uav_(ctx.input<msg::VehicleState>("uav", {.policy = InputPolicy::kQueue, .depth = 1024, .description = "the true UAV state at every simulated step (the simulator's)"})),
        target_(ctx.input<msg::TargetState>("target", {.policy = InputPolicy::kQueue, .depth = 256, .description = "the target's true state (the target simulator's)"})),
        track_(ctx.input<msg::TargetEstimate>("track", {.policy = InputPolicy::kQueue, .depth = 256, .required = false, .description = "the tracker's estimate of the target"})) {
    PursuitEvaluatorParams p;
    ctx.params("", p);
    evaluator_.emplace(p);
    declare_task(ctx);
  }

 private:
  std::vector<std::pair<std::string, double>> measures() const override { return evaluator_->measures().list(); }
  void finish() override { evaluator_->finish(); }

  void take_inputs() override {
    for (const auto& s : target_.take())
      evaluator_->add_target(s.header().stamp_ns(), {s.position_m()[0], s.position_m()[1]}, {s.velocity_mps()[0], s.velocity_mps()[1]});
    for (const auto& e : track_.take()) {
      const auto& L = e.sqrt_covariance();  // packed lower 4x4: S00, S10, S11, ...
      Eigen::Matrix2d S;
      S << L[0], 0.0, L[1], L[2];
      evaluator_->add_track(e.header().stamp_ns(), {e.position_m()[0], e.position_m()[1]},
                            {e.velocity_mps()[0], e.velocity_mps()[1]}, S * S.transpose());
    }
    for (const auto& s : uav_.take()) evaluator_->add_uav(s.header().stamp_ns(), {s.x_m(), s.y_m()});
  }

  Input<msg::VehicleState> uav_;
  Input<msg::TargetState> target_;
  Input<msg::TargetEstimate> track_;
  std::optional<PursuitEvaluator> evaluator_;
};

class DerivativesComponent final : public EvaluatorComponent {
 public:
  static constexpr const char* kType = "ocp.eval.Derivatives";

  explicit DerivativesComponent(ComponentContext& ctx)
      : EvaluatorComponent(ctx, kType),
        estimate_(ctx.input<msg::StateEstimate>("estimate", {.policy = InputPolicy::kQueue, .depth = 64, .description = "the SR-SPF's estimate of the 12 states and the 22 derivatives (model kModelAircraftAero)"})) {
    DerivativesEvaluatorParams p;
    ctx.params("", p);
    evaluator_.emplace(p);
    declare_task(ctx);
  }

 private:
  std::vector<std::pair<std::string, double>> measures() const override { return evaluator_->list(); }

  /// The table with the truth beside each estimate: <instance>.derivatives.md, and the log.
  void finish() override {
    const std::string table = evaluator_->table();
    const std::string path = ctx_.output_path("derivatives.md");
    if (path.empty()) {
      ctx_.log().info("derivatives against the truth at the end of the run:\n{}", table);
      return;
    }
    std::ofstream(path) << table;
    ctx_.log().info("derivatives against the truth at the end of the run: {}", path);
  }

  void take_inputs() override {
    for (const auto& e : estimate_.take())
      if (e.model() == msg::kModelAircraftAero)
        evaluator_->add_estimate(to_seconds(e.header().stamp_ns()), e.mean(), e.sqrt_covariance());
  }

  Input<msg::StateEstimate> estimate_;
  std::optional<DerivativesEvaluator> evaluator_;
};

class SettlingComponent final : public EvaluatorComponent {
 public:
  static constexpr const char* kType = "ocp.eval.Settling";

  explicit SettlingComponent(ComponentContext& ctx)
      : EvaluatorComponent(ctx, kType),
        estimate_(ctx.input<msg::StateEstimate>("estimate", {.policy = InputPolicy::kQueue, .depth = 64, .description = "the SR-SPF's estimate of the 12 states and the 22 derivatives (model kModelAircraftAero)"})),
        command_(ctx.input<msg::ControlSurfaces>("command", {.policy = InputPolicy::kQueue, .depth = 256, .description = "the surfaces commanded to the plant: the failed channel's first activity after the failure"})) {
    SettlingEvaluatorParams p;
    ctx.params("", p);
    const auto& keys = spf::table2_keys();
    const auto it = std::find(keys.begin(), keys.end(), p.derivative);
    if (it == keys.end()) {
      ctx.config_error("derivative", "one of Table 2's derivatives (C_l_delta_a, C_m_delta_e, ...)", "'" + p.derivative + "'");
      return;
    }
    index_ = spf::derivative_state(static_cast<int>(it - keys.begin()));
    channel_ = p.channel;
    evaluator_.emplace(p);
    declare_task(ctx);
  }

 private:
  std::vector<std::pair<std::string, double>> measures() const override { return evaluator_->list(); }

  void take_inputs() override {
    if (!evaluator_) return;
    for (const auto& c : command_.take())
      evaluator_->add_command(c.header().stamp_ns(), channel_ == "aileron" ? c.aileron_rad()
                                                      : channel_ == "elevator" ? c.elevator_rad()
                                                                               : c.rudder_rad());
    for (const auto& e : estimate_.take())
      if (e.model() == msg::kModelAircraftAero && e.mean().size() > static_cast<std::size_t>(index_))
        evaluator_->add_estimate(e.header().stamp_ns(), e.mean()[static_cast<std::size_t>(index_)]);
  }

  Input<msg::StateEstimate> estimate_;
  Input<msg::ControlSurfaces> command_;
  std::optional<SettlingEvaluator> evaluator_;
  int index_ = 0;
  std::string channel_;
};

}  // namespace ocp::eval

OCP_REGISTER_COMPONENT(ocp::eval::SettlingComponent::kType, ocp::eval::SettlingComponent,
                       "the failure estimation's measures (experiment 2): one derivative's error a settling time "
                       "after the failed channel's first activity, and its share in the band after that");

OCP_REGISTER_COMPONENT(ocp::eval::DerivativesComponent::kType, ocp::eval::DerivativesComponent,
                       "the aerodynamic model estimation's measures (experiment 1): each derivative's estimate, "
                       "2-sigma bound and normalized error against the truth, how many hold it inside 2 sigma");

OCP_REGISTER_COMPONENT(ocp::eval::PursuitComponent::kType, ocp::eval::PursuitComponent,
                       "the pursuit mission's measures (experiment 3): closest approach per pass, the track's "
                       "error and 1-sigma at each pass, its RMS error and NEES over the run");

OCP_REGISTER_COMPONENT(ocp::eval::PopupComponent::kType, ocp::eval::PopupComponent,
                       "the pop-up missions' measures (experiments 4 and 5): clearance of the aircraft and of "
                       "its SR-ESMF set, containment, peak aileron, track recovery, NMPC status counts");
