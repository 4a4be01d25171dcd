// SR-ESMF benchmarks (Google Benchmark): one filter step on the 12-state aircraft model
// including the interval remainder bounds, its parts, and a 20-step reachable-set prediction.
// Results: components/sr_esmf/README.md and docs/performance.md.
#include "aircraft_esmf_model.hpp"
#include "sr_esmf.hpp"

#include "sim/aircraft/trim.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

namespace {

using namespace ocp;
using namespace ocp::esmf;

constexpr double kDt = 0.05;  // 20 Hz, the pop-up missions' estimator rate

// The machine is shared: the minimum over repetitions is the least disturbed estimate.
double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

struct Scenario {
  AircraftEsmfModel model;
  aircraft::StateVector<double> x;
  AircraftInput u;
  Eigen::Matrix<double, 12, 12> s0;
  AircraftMeasurement fast;  // gyro, accel, air data, baro: every 0.05 s step
  AircraftMeasurement full;  // ... and GPS: every fifth step (4 Hz)
};

// substeps > 1: the component's configuration (deployments/esmf_waypoint_flight.yaml): one RK4
// step per 0.01 s plant step with the applied surfaces per substep, and the attitude solution
// among the 20 Hz sensors.
Scenario make_scenario(RemainderMethod method, int substeps = 1) {
  AircraftEsmfConfig config;
  config.sensor_bounds = default_bounded_sensor_errors();
  config.rk4_substeps = substeps;
  Scenario sc{AircraftEsmfModel(config), {}, {}, {}, {}, {}};
  sc.model.set_remainder_method(method);
  aircraft::TrimRequest req;
  req.altitude_m = 100.0;
  const aircraft::TrimResult t = aircraft::trim(aircraft::AircraftParams{}, req);
  sc.x = t.state;
  sc.u = t.input;
  if (substeps > 1) {
    for (int i = 0; i < substeps; ++i) {
      aircraft::InputVector<double> ui = t.input;
      ui(aircraft::kAileron) += 0.01 * i;  // the actuator moving
      sc.u.substeps.push_back(ui);
    }
    sc.u.u = sc.u.substeps.back();  // h at the report's time
  }
  Eigen::Matrix<double, 12, 1> s;
  s << 0.3, 0.01, 0.02, 0.01, 0.02, 0.01, 0.02, 0.02, 0.01, 1.5, 1.5, 1.0;  // a flight-size set
  sc.s0 = s.asDiagonal();
  sim::SensorSample sample;
  sample.valid_mask = sim::kSensorGyro | sim::kSensorAccel | sim::kSensorAirData |
                      sim::kSensorBaro | sim::kSensorGps;
  // With substeps, the report is taken where the step ends (as in the component).
  const aircraft::StateVector<double> at = substeps > 1 ? sc.model.f(sc.x, sc.u, kDt) : sc.x;
  const auto m = sim::ideal_measurements(at, sc.u.u, Eigen::Vector3d::Zero().eval(),
                                         aircraft::AircraftParams{});
  sample.gyro_radps = m.gyro_radps;
  sample.accel_mps2 = m.accel_mps2;
  sample.airspeed_mps = m.air_data(0);
  sample.alpha_rad = m.air_data(1);
  sample.beta_rad = m.air_data(2);
  sample.baro_altitude_m = m.baro_altitude_m;
  sample.gps_position_m = m.gps_position_m;
  sample.gps_velocity_mps = m.gps_velocity_mps;
  sample.attitude_rad = m.attitude_rad;
  const std::uint32_t attitude = substeps > 1 ? sim::kSensorAttitude : 0u;
  sample.valid_mask |= attitude;
  sc.full = sc.model.measurement(sample);
  sc.fast = sc.model.measurement(sample, sim::kSensorGyro | sim::kSensorAccel |
                                             sim::kSensorAirData | sim::kSensorBaro | attitude);
  return sc;
}

void run_step(benchmark::State& state, RemainderMethod method, ParameterChoice choice,
              bool with_gps, int substeps = 1) {
  const Scenario sc = make_scenario(method, substeps);
  SrEsmfOptions o;
  o.parameter_choice = choice;
  SrEsmf filter(sc.model, o);
  for (auto _ : state) {
    filter.initialize(sc.x, sc.s0);  // the same step every iteration
    const PredictStatus p = filter.predict(sc.u, kDt);
    const Status s = filter.update(with_gps ? sc.full : sc.fast);
    benchmark::DoNotOptimize(p.beta);
    benchmark::DoNotOptimize(s.delta);
    if (!p.ok() || !s.ok()) {
      state.SkipWithError((std::string("step failed: ") + to_string(p.code) + " / " + to_string(s.code)).c_str());
      break;
    }
  }
}

// One 20 Hz step: predict (f, A, interval remainder of f, B4-B6) and update with the 100 Hz
// sensors (h, C, interval remainder of h, B9-B15 for four blocks).
void BM_AircraftStep(benchmark::State& state) {
  run_step(state, RemainderMethod::kDirectional, ParameterChoice::kTrace, false);
}
BENCHMARK(BM_AircraftStep)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

// The same with the GPS fix (six blocks), every fifth step.
void BM_AircraftStepWithGps(benchmark::State& state) {
  run_step(state, RemainderMethod::kDirectional, ParameterChoice::kTrace, true);
}
BENCHMARK(BM_AircraftStepWithGps)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

// The component's step (ocp.sr_esmf.SrEsmf on the way-point flight): five RK4 substeps with the
// applied surfaces, five blocks (gyro, accel, air data, baro, attitude).
void BM_ComponentStep(benchmark::State& state) {
  run_step(state, RemainderMethod::kDirectional, ParameterChoice::kTrace, false, 5);
}
BENCHMARK(BM_ComponentStep)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

void BM_ComponentStepWithGps(benchmark::State& state) {
  run_step(state, RemainderMethod::kDirectional, ParameterChoice::kTrace, true, 5);
}
BENCHMARK(BM_ComponentStepWithGps)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

void BM_AircraftStepVolume(benchmark::State& state) {
  run_step(state, RemainderMethod::kDirectional, ParameterChoice::kVolume, false);
}
BENCHMARK(BM_AircraftStepVolume)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

// The full interval Hessians (B3 literally: n (n + 1) / 2 hyper-dual evaluations per bound).
void BM_AircraftStepFullHessian(benchmark::State& state) {
  run_step(state, RemainderMethod::kFullHessian, ParameterChoice::kTrace, false);
}
BENCHMARK(BM_AircraftStepFullHessian)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

// The parts.
void BM_RemainderF(benchmark::State& state) {
  const Scenario sc = make_scenario(RemainderMethod::kDirectional);
  const Eigen::Matrix<double, 12, 1> s = sc.s0.rowwise().norm();
  for (auto _ : state) {
    const RemainderBox b = sc.model.remainder_f(sc.x, s, sc.u, kDt);
    benchmark::DoNotOptimize(b.upper.data());
  }
}
BENCHMARK(BM_RemainderF)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

void BM_RemainderH(benchmark::State& state) {
  const Scenario sc = make_scenario(RemainderMethod::kDirectional);
  const Eigen::Matrix<double, 12, 1> s = sc.s0.rowwise().norm();
  for (auto _ : state) {
    const RemainderBox b = sc.model.remainder_h(sc.x, s, sc.u, sc.fast);
    benchmark::DoNotOptimize(b.upper.data());
  }
}
BENCHMARK(BM_RemainderH)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

void BM_JacobianF(benchmark::State& state) {
  const Scenario sc = make_scenario(RemainderMethod::kDirectional);
  for (auto _ : state) {
    const auto a = sc.model.jacobian_f(sc.x, sc.u, kDt);
    benchmark::DoNotOptimize(a.data());
  }
}
BENCHMARK(BM_JacobianF)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

// The NMPC's reachable sets: B1-B6 over a 20-step horizon (1 s at 20 Hz) for an input sequence.
void BM_ReachableSets20(benchmark::State& state) {
  const Scenario sc = make_scenario(RemainderMethod::kDirectional);
  SrEsmf filter(sc.model, SrEsmfOptions{});
  filter.initialize(sc.x, sc.s0);
  std::vector<AircraftInput> inputs(20, sc.u);
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    inputs[k].u(aircraft::kAileron) = 0.02 * (k < 10 ? 1.0 : -1.0);
  }
  for (auto _ : state) {
    std::vector<PredictStatus> st;
    const auto sets = filter.reachable_sets(inputs, kDt, &st);
    benchmark::DoNotOptimize(sets.data());
    if (sets.size() != inputs.size()) state.SkipWithError("reachable set failed");
  }
}
BENCHMARK(BM_ReachableSets20)->Unit(benchmark::kMicrosecond)->ComputeStatistics("min", min_of);

}  // namespace

BENCHMARK_MAIN();
