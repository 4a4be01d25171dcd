// The SR-SPF (the paper's square-root sigma point filter, Appendix A) as three components, one per
// estimation model:
//   ocp.sr_spf.AircraftAero   12 states + the 22 Table 2 derivatives (the primary approach)
//   ocp.sr_spf.TwoStep        12 states + C_D .. C_n, the least-squares fit at the end of the run
//   ocp.sr_spf.TargetTracker  the pursuit target from pseudorange and bearing
// Cores: aircraft_estimator.hpp and target_track.hpp. README.md has ports, parameters and health.
#include "aircraft_estimator.hpp"
#include "target_track.hpp"

#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/target_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>

namespace ocp::spf {

/// Both aircraft models: a filter step per sensor report with the plant's input reconstructed
/// from the commanded surfaces; the estimate after each batch, the history per step and the
/// derivative table at the end (with --out, as files).
class AircraftEstimatorComponent : public Component {
 protected:
  template <class Params>
  AircraftEstimatorComponent(ComponentContext& ctx, const Params& params, std::uint16_t model_code)
      : ctx_(ctx),
        sensors_(ctx.input<msg::SensorReport>("sensors", {.policy = InputPolicy::kQueue, .depth = 32, .description = "sensor reports: each one is a filter step"})),
        surfaces_(ctx.input<msg::ControlSurfaces>("surfaces", {.policy = InputPolicy::kQueue, .depth = 64, .description = "commanded surfaces: the filter's u, averaged over each step as the plant held them"})),
        estimate_(ctx.output<msg::StateEstimate>("estimate", {.description = "mean and square-root covariance, NIS"})),
        recoveries_(ctx.counter("recoveries")),
        updates_(ctx.counter("updates")),
        steps_(ctx.counter("steps")),
        releases_(ctx.counter("change_releases")),
        model_code_(model_code) {
    ctx.periodic("step", this, &AircraftEstimatorComponent::step, {.default_rate_hz = 20.0, .description = "one SR-SPF step per sensor report received"});
    try {
      estimator_.emplace(params, 1.0 / ctx.task_rate_hz("step", 20.0));
    } catch (const std::invalid_argument& e) {
      ctx.config_error("", "parameters the estimation model accepts", e.what());
    }
  }

 public:
  void stop() override {
    if (!estimator_ || !estimator_->started()) return;
    const std::string text = estimator_->report();
    const std::string path = ctx_.output_path("derivatives.md");
    if (path.empty()) {
      ctx_.log().info("derivatives at the end of the run:\n{}", text);
    } else {
      std::ofstream(path) << text;
      ctx_.log().info("derivatives at the end of the run: {}", path);
    }
  }

 private:
  void step(const Tick&) {
    if (!estimator_) return;
    for (const auto& c : surfaces_.take()) estimator_->add_command(c.header().stamp_ns(), aircraft_io::to_input(c));
    for (const auto& r : sensors_.take()) {
      const auto result = estimator_->step(r.header().stamp_ns(), aircraft_io::to_sample(r));
      if (!result) continue;
      steps_.increment();
      if (result->report.updated) updates_.increment();
      if (result->report.recovered) {
        recoveries_.increment();
        ctx_.report_anomaly("SR-SPF step at t=" + std::to_string(result->time_s) + " s: " + result->report.message);
      }
      write_history(*result);
    }
    const auto& r = estimator_->releases();
    releases_.set(r[0] + r[1] + r[2]);
    if (estimator_->started()) publish();
  }

  void write_history(const AircraftStepResult& r) {
    if (!history_checked_) {
      history_checked_ = true;
      const std::string path = ctx_.output_path("history.csv");
      if (!path.empty()) {
        history_.open(path);
        history_ << estimator_->history_header();
      }
    }
    if (history_.is_open()) history_ << estimator_->history_row(r);
  }

  void publish() {
    const SrSpf& f = estimator_->filter();
    msg::StateEstimate e;
    e.model(model_code_);
    e.dim(static_cast<std::uint16_t>(f.x().size()));
    e.mean().assign(f.x().data(), f.x().data() + f.x().size());
    e.sqrt_covariance(aircraft_io::pack_lower(f.S()));
    const double nis = estimator_->last_nis();
    e.nis(std::isfinite(nis) ? nis : -1.0);
    e.innovation_dim(static_cast<std::uint16_t>(estimator_->last_innovation_dim()));
    e.status(estimator_->last_recovered() ? 1u : 0u);
    estimate_.publish(e);
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::SensorReport> sensors_;
  Input<msg::ControlSurfaces> surfaces_;
  Output<msg::StateEstimate> estimate_;
  Counter recoveries_, updates_, steps_, releases_;
  std::uint16_t model_code_;
  std::optional<AircraftEstimator> estimator_;
  std::ofstream history_;
  bool history_checked_ = false;
};

class AircraftAeroComponent final : public AircraftEstimatorComponent {
 public:
  explicit AircraftAeroComponent(ComponentContext& ctx)
      : AircraftEstimatorComponent(ctx, ctx.params<AeroEstimatorParams>(), msg::kModelAircraftAero) {}
};

class TwoStepComponent final : public AircraftEstimatorComponent {
 public:
  explicit TwoStepComponent(ComponentContext& ctx)
      : AircraftEstimatorComponent(ctx, ctx.params<TwoStepEstimatorParams>(), msg::kModelAircraftCoeffs) {}
};

/// Each measurement at its own time (its stamp: when the range and bearing were taken), in
/// order; the published track is predicted to now (the header's stamp), so a reader extrapolates
/// from the stamp.
class TargetTrackerComponent final : public Component {
 public:
  explicit TargetTrackerComponent(ComponentContext& ctx)
      : ctx_(ctx),
        measurements_(ctx.input<msg::TargetMeasurement>("target_measurement", {.policy = InputPolicy::kQueue, .depth = 32, .description = "pseudorange and bearing"})),
        sensors_(ctx.input<msg::SensorReport>("sensors", {.policy = InputPolicy::kQueue, .depth = 32, .required = false, .description = "the GPS fixes: the measurements' origin (origin: navigation)"})),
        track_(ctx.output<msg::TargetEstimate>("target", {.description = "target track at the stamp"})),
        recoveries_(ctx.counter("recoveries")),
        no_origin_(ctx.counter("measurements_without_origin")),
        updates_(ctx.counter("updates")),
        steps_(ctx.counter("steps")) {
    ctx.periodic("step", this, &TargetTrackerComponent::step, {.default_rate_hz = 10.0, .description = "predict, update with the measurements received"});
    const auto params = ctx.params<TargetTrackParams>();
    target_id_ = params.target_id;
    try {
      track_state_.emplace(params);
    } catch (const std::invalid_argument& e) {
      ctx.config_error("", "parameters the tracker accepts", e.what());
    }
  }

 private:
  void step(const Tick& tick) {
    if (!track_state_) return;
    if (track_state_->uses_navigation()) {
      for (const auto& r : sensors_.take()) {
        if ((r.valid_mask() & msg::kSensorGps) == 0 || r.gps_stamp_ns() < 0) continue;
        track_state_->add_fix(r.gps_stamp_ns(), Eigen::Vector2d(r.gps_position_m()[0], r.gps_position_m()[1]),
                              Eigen::Vector2d(r.gps_velocity_mps()[0], r.gps_velocity_mps()[1]));
      }
    }
    for (const auto& z : measurements_.take()) {
      const TimeNs at = z.header().stamp_ns();
      const TargetMeasurement m{z.range_m(), z.bearing_rad(), Eigen::Vector2d(z.uav_position_m()[0], z.uav_position_m()[1])};
      StepReport rep;
      const TargetTrack::Outcome outcome = track_state_->add_measurement(at, m, &rep);
      if (outcome == TargetTrack::Outcome::kNoOrigin) {
        no_origin_.increment();
        ctx_.report_anomaly("target measurement at t=" + std::to_string(to_seconds(at)) +
                            " s: no GPS fix at or before it on `sensors` (origin navigation): skipped");
      }
      if (outcome != TargetTrack::Outcome::kStepped) continue;
      steps_.increment();
      if (rep.updated) updates_.increment();
      if (rep.recovered) {
        recoveries_.increment();
        ctx_.report_anomaly("target step at t=" + std::to_string(to_seconds(at)) + " s: " + rep.message);
      }
    }
    if (!track_state_->initialized()) return;
    const TargetTracker now = track_state_->at(tick.time_ns);
    msg::TargetEstimate t;
    t.target_id(target_id_);
    const Eigen::Vector4d x = now.state();
    t.position_m({x(0), x(1)});
    t.velocity_mps({x(2), x(3)});
    const std::vector<double> packed = aircraft_io::pack_lower(now.sqrt_covariance());
    std::array<double, 10> a{};
    std::copy(packed.begin(), packed.end(), a.begin());
    t.sqrt_covariance(a);
    track_.publish(t);
  }

  ComponentContext ctx_;
  Input<msg::TargetMeasurement> measurements_;
  Input<msg::SensorReport> sensors_;
  Output<msg::TargetEstimate> track_;
  Counter recoveries_, no_origin_, updates_, steps_;
  std::optional<TargetTrack> track_state_;
  std::uint32_t target_id_ = 1;
};

}  // namespace ocp::spf

OCP_REGISTER_COMPONENT("ocp.sr_spf.AircraftAero", ocp::spf::AircraftAeroComponent,
                       "SR-SPF (Appendix A): the 12 aircraft states and the 22 Table 2 derivatives");
OCP_REGISTER_COMPONENT("ocp.sr_spf.TwoStep", ocp::spf::TwoStepComponent,
                       "SR-SPF two-step method: the 12 states and C_D .. C_n online, the "
                       "derivatives by least squares at the end");
OCP_REGISTER_COMPONENT("ocp.sr_spf.TargetTracker", ocp::spf::TargetTrackerComponent,
                       "SR-SPF target tracker: a constant-velocity target from pseudorange and bearing");
