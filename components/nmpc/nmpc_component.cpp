// ocp.ctl.Nmpc: the DDS adapter of the robust NMPC (controller.hpp; the paper's sections
// "Robust Nonlinear Model Predictive Control" and "Integration with the SR-ESMF", eqs. 17-25
// and 31). Each `control` cycle turns the newest SR-ESMF set (or state), the SPP's path and the
// ground station's obstacles into a CycleInput, runs NmpcController::cycle and publishes the
// command (surfaces for the flight computer's pass-through, or way points for its external
// mode), the predicted trajectory and the status. README.md has ports, parameters and health.
#include "controller.hpp"

#include "components/aircraft_io/aircraft_io.hpp"
#include "components/sr_spf/aero_model.hpp"

#include <Eigen/LU>

#include <ocp/component.hpp>
#include <ocp/msg/control_traits.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/planning_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ocp::nmpc {

class NmpcComponent final : public Component {
 public:
  explicit NmpcComponent(ComponentContext& ctx)
      : ctx_(ctx),
        set_(ctx.input<msg::EllipsoidalSet>("set", {.policy = InputPolicy::kQueue, .depth = 32, .required = false, .description = "the SR-ESMF's guaranteed sets: the newest with a horizontal position box gives x_0 (its centre, the box's centre in north and east, advanced to now) and enlarges the obstacles by the box; without boxes, the one of the last set_window_s with the smallest horizontal position ellipse"})),
        state_(ctx.input<msg::VehicleState>("state", {.max_age_s = 0.5, .required = false, .description = "a state estimate, x_0 when no fresh set is wired or received"})),
        path_(ctx.input<msg::Path>("path", {.max_age_s = 5.0, .required = false, .description = "the SPP's reference x_pla,k (eq. 30, for eq. 31)"})),
        obstacles_(ctx.input<msg::Obstacles>("obstacles", {.max_age_s = 2.0, .required = false, .description = "the obstacle cylinders (ground station)"})),
        derivatives_(ctx.input<msg::StateEstimate>("derivatives", {.max_age_s = 2.0, .required = false, .description = "the SR-SPF's estimate (12 states + the 22 derivatives of Table 2): adapt_derivatives are taken into the model"})),
        applied_(ctx.input<msg::ControlSurfaces>("applied", {.max_age_s = 0.5, .required = false, .description = "the input in force (the simulator's achieved surfaces): the rate bound's u_{-1}"})),
        command_(ctx.output<msg::ControlSurfaces>("command", {.required = false, .description = "the plan's first input (output: surfaces), for the flight computer's pass-through"})),
        waypoints_(ctx.output<msg::Waypoints>("waypoints", {.required = false, .description = "the plan's predicted positions (output: waypoints), for the flight computer's external mode"})),
        predicted_(ctx.output<msg::Path>("predicted", {.required = false, .description = "the plan's predicted trajectory x_0..x_N"})),
        status_(ctx.output<msg::NmpcStatus>("status", {.required = false, .description = "cost, evaluations, solve time, feasibility, contraction, fallback"})),
        solves_(ctx.counter("solves")),
        infeasible_(ctx.counter("infeasible_solves")),
        budget_hits_(ctx.counter("budget_hits")),
        fallbacks_(ctx.counter("fallback_cycles")),
        no_state_(ctx.counter("cycles_without_state")),
        adaptations_(ctx.counter("adaptations")) {
    ControllerParams params;
    ctx.params("", params);
    const double rate = ctx.task_rate_hz("control", 20.0);
    ctx.periodic("control", this, &NmpcComponent::control, {.default_rate_hz = 20.0, .description = "one NMPC solve and its command"});
    const double ratio = params.step_s * rate;
    if (!(std::abs(ratio - std::round(ratio)) < 1e-9 && std::round(ratio) >= 1.0)) {
      ctx.config_error("step_s", "a whole multiple of the control task's period (" + std::to_string(1.0 / rate) + " s)", std::to_string(params.step_s));
      return;
    }
    const std::vector<std::string>& keys = spf::table2_keys();
    for (const std::string& name : params.adapt_derivatives) {
      const auto it = std::find(keys.begin(), keys.end(), name);
      if (it == keys.end()) {
        ctx.config_error("adapt_derivatives", "names of Table 2 (C_D_alpha ... C_n_delta_a)", name);
        return;
      }
      adapt_.push_back(static_cast<int>(it - keys.begin()));
    }
    try {
      controller_.emplace(params);
    } catch (const std::invalid_argument& e) {
      ctx.config_error("horizon", "a problem the NMPC accepts", e.what());
    }
  }

 private:
  void control(const Tick& tick) {
    if (!controller_) return;
    CycleInput in;
    in.t_s = tick.time_s();
    bool have_state = false;
    // The newest set with a position box (the SR-ESMF's tube, the tightest horizontal bound it
    // publishes); without boxes, the set of the window with the smallest horizontal ellipse.
    for (const msg::EllipsoidalSet& m : set_.take())
      if (m.dim() == aircraft::kNumStates && (m.status() & msg::kSetInvalid) == 0) {
        Eigen::MatrixXd L = unpack_lower(m.sqrt_shape(), aircraft::kNumStates);
        if (L.size() == 0 || !L.allFinite()) continue;
        aircraft::StateVector<double> c;
        for (int i = 0; i < aircraft::kNumStates; ++i) c(i) = m.center()[static_cast<std::size_t>(i)];
        if (!c.allFinite()) continue;
        const Eigen::Vector2d bc(m.position_box_center_m()[0], m.position_box_center_m()[1]);
        const Eigen::Vector2d bh(m.position_box_half_width_m()[0], m.position_box_half_width_m()[1]);
        const bool box = bc.allFinite() && bh.allFinite() && (bh.array() > 0.0).all();
        sets_.push_back({to_seconds(m.state_time_ns()), c, std::move(L), box, bc, bh});
        if (box) boxes_.emplace_back(to_seconds(m.state_time_ns()), bh);
      }
    while (!boxes_.empty() && boxes_.front().first < tick.time_s() - controller_->params().box_envelope_s - 1e-9) boxes_.pop_front();
    const double window = controller_->params().set_window_s;
    while (!sets_.empty() && sets_.front().t_s < tick.time_s() - std::max(window, 1e-9) - 1e-9 && sets_.size() > 1) sets_.pop_front();
    const WindowSet* best = nullptr;
    double best_area = std::numeric_limits<double>::infinity();
    for (const WindowSet& w : sets_) {
      if (w.t_s < tick.time_s() - controller_->params().set_window_s - 0.5) continue;  // stale: older than the window and the max age
      if (w.box) {
        if (best == nullptr || !best->box || w.t_s >= best->t_s) best = &w;
        continue;
      }
      if (best != nullptr && best->box) continue;
      const Eigen::MatrixXd M = w.L({aircraft::kX, aircraft::kY}, Eigen::all);
      const Eigen::Matrix2d P = M * M.transpose();
      if (P.determinant() <= best_area) {
        best_area = P.determinant();
        best = &w;
      }
    }
    if (best != nullptr) {
      in.x0 = best->x;
      in.x0_time_s = best->t_s;
      in.set_sqrt_shape = best->L;
      if (best->box) {
        in.x0(aircraft::kX) = best->box_center(0);
        in.x0(aircraft::kY) = best->box_center(1);
        in.position_box_half_width_m = best->box_half_width;
        for (const auto& [t, half] : boxes_) in.position_box_half_width_m = in.position_box_half_width_m.cwiseMax(half);
      }
      have_state = true;
    } else if (state_.bound() && state_.fresh()) {
      in.x0 = aircraft_io::to_state(*state_.latest());
      have_state = true;
    }
    received_ = received_ || have_state;
    if (!have_state) {
      if (!received_) return;  // no state yet (the start, or the first cycle after a start command)
      no_state_.increment();
      ctx_.report_anomaly("nmpc: no fresh set or state: the fallback flies");
      in.x0.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    if (path_.bound() && path_.fresh()) {
      const msg::Path& p = *path_.latest();
      const double t0 = to_seconds(p.header().stamp_ns());
      for (const msg::PathPoint& q : p.points())
        in.path.push_back({t0 + q.t_s(), Eigen::Vector3d(q.position_m()[0], q.position_m()[1], q.position_m()[2]), q.speed_mps()});
    }
    if (obstacles_.bound() && obstacles_.fresh()) {
      const msg::Obstacles& o = *obstacles_.latest();
      const double dt = tick.time_s() - to_seconds(o.header().stamp_ns());
      for (const msg::Obstacle& ob : o.obstacles())
        in.obstacles.push_back({ob.center_m()[0] + ob.velocity_mps()[0] * dt, ob.center_m()[1] + ob.velocity_mps()[1] * dt, ob.radius_m()});
    }
    if (applied_.bound() && applied_.fresh()) in.u_applied = aircraft_io::to_input(*applied_.latest());
    else if (last_command_) in.u_applied = *last_command_;
    if (controller_->params().output == ControllerParams::Output::kWaypoints && last_command_) in.u_previous = *last_command_;

    adapt();
    const CycleOutput out = controller_->cycle(in);
    solves_.increment();
    const Plan& plan = out.plan;
    if (!plan.feasible) infeasible_.increment();
    if (plan.status == Status::kBudgetHit) budget_hits_.increment();
    if (out.fallback != CycleOutput::Fallback::kNone) {
      fallbacks_.increment();
      ctx_.report_anomaly(std::string("nmpc: ") + to_string(plan.status) + ": fallback " +
                          (out.fallback == CycleOutput::Fallback::kPreviousPlan     ? "previous plan"
                           : out.fallback == CycleOutput::Fallback::kLeastViolation ? "least violating plan"
                                                                                     : "wings level"));
    }
    const bool waypoints = controller_->params().output == ControllerParams::Output::kWaypoints;
    if (!waypoints && command_.bound()) {
      msg::ControlSurfaces c = aircraft_io::to_surfaces(out.command);
      command_.publish(c);
    }
    last_command_ = out.command;
    if (waypoints && waypoints_.bound() && out.waypoints_neu_m.size() >= 2) {
      msg::Waypoints w;
      w.current(1);
      for (const Eigen::Vector3d& p : out.waypoints_neu_m) {
        msg::Waypoint q;
        q.position_m({p.x(), p.y(), p.z()});
        q.airspeed_mps(controller_->params().airspeed_mps);
        q.kind(msg::kWaypointFlyBy);
        w.waypoints().push_back(q);
      }
      waypoints_.publish(w);
    }
    if (predicted_.bound() && !plan.x.empty()) {
      msg::Path p;
      p.dt_s(controller_->params().step_s);
      for (std::size_t k = 0; k < plan.x.size(); ++k) {
        const Vec& x = plan.x[k];
        msg::PathPoint q;
        q.t_s(static_cast<double>(k) * controller_->params().step_s);
        q.position_m({x(aircraft::kX), x(aircraft::kY), x(aircraft::kH)});
        q.speed_mps(x(aircraft::kV));
        q.heading_rad(x(aircraft::kPsi));
        p.points().push_back(q);
      }
      predicted_.publish(p);
    }
    if (status_.bound()) {
      msg::NmpcStatus s = status_message(out);
      status_.publish(s);
    }
  }

  /// The model takes the adapted derivatives of a fresh, confident SR-SPF estimate.
  void adapt() {
    if (adapt_.empty() || !derivatives_.bound() || !derivatives_.fresh()) return;
    const msg::StateEstimate& e = *derivatives_.latest();
    const int n = e.dim();  // 12 states, the 22 derivatives, then any wind states
    if (e.model() != msg::kModelAircraftAero || n < spf::kAeroNumStates || e.mean().size() != static_cast<std::size_t>(n) ||
        e.sqrt_covariance().size() != static_cast<std::size_t>(n * (n + 1) / 2))
      return;
    const auto members = spf::derivative_members<double>();
    aircraft::AircraftParams& model = controller_->model().params();
    for (const int i : adapt_) {
      const int row = spf::derivative_state(i);
      const double value = e.mean()[static_cast<std::size_t>(row)];
      double var = 0.0;  // row `row` of the packed lower-triangular square root
      const std::size_t start = static_cast<std::size_t>(row) * (static_cast<std::size_t>(row) + 1) / 2;
      for (int c = 0; c <= row; ++c) var += e.sqrt_covariance()[start + static_cast<std::size_t>(c)] * e.sqrt_covariance()[start + static_cast<std::size_t>(c)];
      if (!std::isfinite(value) || !std::isfinite(var) || !(std::sqrt(var) <= controller_->params().adapt_max_relative_sigma * std::abs(value))) continue;
      if (model.aero.*members[static_cast<std::size_t>(i)] != value) {
        model.aero.*members[static_cast<std::size_t>(i)] = value;
        adaptations_.increment();
      }
    }
  }

  static msg::NmpcStatus status_message(const CycleOutput& out) {
    const Plan& plan = out.plan;
    msg::NmpcStatus s;
    switch (plan.status) {
      case Status::kConverged: s.result(msg::kNmpcConverged); break;
      case Status::kBudgetHit: s.result(msg::kNmpcBudgetHit); break;
      case Status::kStopped: s.result(msg::kNmpcStopped); break;
      case Status::kNoFeasiblePlan: s.result(msg::kNmpcNoFeasiblePlan); break;
      case Status::kInvalidInput: s.result(msg::kNmpcInvalidInput); break;
    }
    std::uint32_t flags = 0;
    if (plan.feasible) flags |= msg::kNmpcFeasible;
    if (plan.feasible && plan.contraction_met) flags |= msg::kNmpcContractionMet;
    if (out.fallback != CycleOutput::Fallback::kNone) flags |= msg::kNmpcFallback;
    if (plan.status == Status::kBudgetHit) flags |= msg::kNmpcBudget;
    if (out.no_set) flags |= msg::kNmpcNoSet;
    if (out.no_path) flags |= msg::kNmpcNoPath;
    s.flags(flags);
    s.fallback(out.fallback == CycleOutput::Fallback::kNone ? msg::kNmpcFallbackNone
               : out.fallback == CycleOutput::Fallback::kPreviousPlan ? msg::kNmpcFallbackPreviousPlan
               : out.fallback == CycleOutput::Fallback::kLeastViolation ? msg::kNmpcFallbackLeastViolation
                                                                         : msg::kNmpcFallbackWingsLevel);
    s.cost(plan.cost);
    s.max_violation(plan.max_violation);
    s.contraction_ratio(out.contraction_ratio);
    s.evaluations(static_cast<std::uint32_t>(plan.evaluations));
    s.solve_time_s(plan.solve_s);
    s.active_constraints(static_cast<std::uint16_t>(std::min(out.active_constraints, 65535)));
    s.min_clearance_m(out.min_clearance_m);
    s.obstacle_margin_m(out.obstacle_margin_m);
    return s;
  }

  static Eigen::MatrixXd unpack_lower(const std::vector<double>& packed, int n) {
    Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
    if (packed.size() != static_cast<std::size_t>(n * (n + 1) / 2)) return Eigen::MatrixXd();
    std::size_t i = 0;
    for (int r = 0; r < n; ++r)
      for (int c = 0; c <= r; ++c) L(r, c) = packed[i++];
    return L;
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::EllipsoidalSet> set_;
  Input<msg::VehicleState> state_;
  Input<msg::Path> path_;
  Input<msg::Obstacles> obstacles_;
  Input<msg::StateEstimate> derivatives_;
  Input<msg::ControlSurfaces> applied_;
  Output<msg::ControlSurfaces> command_;
  Output<msg::Waypoints> waypoints_;
  Output<msg::Path> predicted_;
  Output<msg::NmpcStatus> status_;
  Counter solves_, infeasible_, budget_hits_, fallbacks_, no_state_, adaptations_;
  std::vector<int> adapt_;  // derivative indices (Table 2 order) the model takes
  std::optional<NmpcController> controller_;
  struct WindowSet {
    double t_s;
    aircraft::StateVector<double> x;
    Eigen::MatrixXd L;
    bool box = false;               // the set carries a horizontal position box
    Eigen::Vector2d box_center, box_half_width;
  };
  std::deque<WindowSet> sets_;
  std::deque<std::pair<double, Eigen::Vector2d>> boxes_;  // the box half-widths of box_envelope_s
  bool received_ = false;
  std::optional<aircraft::InputVector<double>> last_command_;
};

}  // namespace ocp::nmpc

OCP_REGISTER_COMPONENT("ocp.ctl.Nmpc", ocp::nmpc::NmpcComponent,
                       "robust nonlinear MPC (eqs. 17-25, 31): tracks the SPP's path around the obstacles "
                       "enlarged by the SR-ESMF set, surfaces or way points out");
