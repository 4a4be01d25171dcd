// ocp.sr_esmf.SrEsmf: the DDS adapter of the square-root extended set-membership filter (the
// paper's section "Square Root Extended Set-Membership Filter", eqs. 7-16, Appendix B). The
// estimator (aircraft_set_estimator.hpp) steps once per sensor report with the surfaces the plant
// applied; this adapter turns messages into its inputs and its sets into EllipsoidalSet messages,
// counters and anomalies. README.md has ports, parameters and health.
#include "aircraft_set_estimator.hpp"

#include "components/aircraft_io/aircraft_io.hpp"

#include <ocp/component.hpp>
#include <ocp/msg/estimation_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>

#include <array>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace ocp::esmf {

class SrEsmfComponent final : public Component {
 public:
  explicit SrEsmfComponent(ComponentContext& ctx)
      : ctx_(ctx),
        sensors_(ctx.input<msg::SensorReport>("sensors", {.policy = InputPolicy::kQueue, .depth = 64, .description = "sensor reports (bounded-noise sensors): each one is a filter step"})),
        surfaces_(ctx.input<msg::ControlSurfaces>("surfaces", {.policy = InputPolicy::kQueue, .depth = 512, .description = "the input the plant applied (the simulator's achieved surfaces): f integrates one per RK4 substep, h takes the one at the report's time"})),
        set_(ctx.output<msg::EllipsoidalSet>("set", {.description = "the state set E(center, L L^T) (eq. 9), delta (B15)"})) {
    const SetEstimatorCounts& c = counts_;
    for (auto [name, value] : {std::pair{"steps", &c.steps}, {"updates", &c.updates}, {"disjoint_updates", &c.disjoint_updates},
                               {"inflation_steps", &c.inflation_steps}, {"skipped_blocks", &c.skipped_blocks},
                               {"failed_steps", &c.failed_steps}, {"restarts", &c.restarts},
                               {"steps_without_input", &c.steps_without_input}, {"inexact_inputs", &c.inexact_inputs},
                               {"misaligned_gps_fixes", &c.misaligned_gps_fixes},
                               {"nonfinite_readings", &c.nonfinite_readings}, {"skipped_updates", &c.skipped_updates},
                               {"reestablished", &c.reestablished}, {"near_misses", &c.near_misses},
                               {"position_box_resets", &c.position_box_resets}})
      counters_.emplace_back(ctx.counter(name), value);
    ctx.periodic("step", this, &SrEsmfComponent::step, {.default_rate_hz = 20.0, .description = "a filter step per sensor report received"});
    AircraftSetEstimatorConfig config;
    ctx.params("", config);
    try {
      (void)config.model_config();
    } catch (const std::invalid_argument& e) {
      ctx.config_error("sensors", "sigmas > 0 for bounded sensors", e.what());
      return;
    }
    try {
      estimator_.emplace(config);
    } catch (const std::invalid_argument& e) {
      ctx.config_error("known", "a configuration the SR-ESMF accepts", e.what());
    }
  }

 private:
  void step(const Tick&) {
    if (!estimator_) return;
    for (const auto& c : surfaces_.take())
      estimator_->add_applied_input(c.header().stamp_ns(), aircraft_io::to_input(c));
    for (const auto& r : sensors_.take()) {
      const SetStep s = estimator_->step(r.header().stamp_ns(), aircraft_io::to_sample(r));
      for (const std::string& a : s.anomalies) ctx_.report_anomaly(a);
      if (s.published) publish(s);
    }
    estimator_->end_batch();
    counts_ = estimator_->counts();
    for (auto& [counter, value] : counters_) counter.set(*value);
  }

  void publish(const SetStep& s) {
    std::uint32_t status = 0;
    if (s.invalid) {
      status = msg::kSetInvalid;
    } else {
      if (s.inexact_input) status |= msg::kSetInexactInput;
      if (s.block_skipped) status |= msg::kSetBlockSkipped;
      if (s.disjoint) status |= msg::kSetDisjoint;
      if (s.suspect) status |= msg::kSetSuspect;
      if (s.reestablished) status |= msg::kSetReestablished;
    }
    const Ellipsoid<kAircraftStateDim> e = estimator_->set();
    msg::EllipsoidalSet m;
    m.state_time_ns(s.state_time_ns);
    m.model(msg::kModelAircraft);
    m.dim(static_cast<std::uint16_t>(kAircraftStateDim));
    m.center(std::vector<double>(e.center.data(), e.center.data() + kAircraftStateDim));
    m.sqrt_shape(aircraft_io::pack_lower(e.shape_sqrt));
    m.delta(estimator_->delta());
    m.status(status);
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    const std::optional<PositionBox>& box = estimator_->position_box();
    m.position_box_center_m(box && !s.invalid ? std::array<double, 2>{box->center(0), box->center(1)} : std::array<double, 2>{kNaN, kNaN});
    m.position_box_half_width_m(box && !s.invalid ? std::array<double, 2>{box->half_width(0), box->half_width(1)} : std::array<double, 2>{kNaN, kNaN});
    set_.publish(m);
  }

  ComponentContext ctx_;  // a copy: the constructor's argument does not outlive construction
  Input<msg::SensorReport> sensors_;
  Input<msg::ControlSurfaces> surfaces_;
  Output<msg::EllipsoidalSet> set_;
  std::optional<AircraftSetEstimator> estimator_;
  SetEstimatorCounts counts_;
  std::vector<std::pair<Counter, const std::int64_t*>> counters_;
};

}  // namespace ocp::esmf

OCP_REGISTER_COMPONENT("ocp.sr_esmf.SrEsmf", ocp::esmf::SrEsmfComponent,
                       "square-root extended set-membership filter (Appendix B): a guaranteed "
                       "ellipsoid for the 12 aircraft states from bounded-noise sensors");
