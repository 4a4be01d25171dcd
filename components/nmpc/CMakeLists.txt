# components/nmpc: robust nonlinear model predictive control (README.md): the solver core on
# NLopt with exact gradients and anytime feasibility, and the aircraft prediction model.
ocp_add_core(ocp_nmpc_core
  SOURCES nmpc.cpp aircraft_nmpc_model.cpp
  LIBS ocp_aircraft NLopt::nlopt
  TESTS test/nmpc_test.cpp
  BENCH bench/nmpc_bench.cpp
  BENCH_NAME nmpc_bench)
