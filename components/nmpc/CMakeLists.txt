# components/nmpc: robust nonlinear model predictive control (README.md): the solver core on
# NLopt with exact gradients and anytime feasibility, the aircraft prediction model, the
# controller's cycle; adapter ocp.ctl.Nmpc.
ocp_add_core(ocp_nmpc_core
  SOURCES nmpc.cpp aircraft_nmpc_model.cpp controller.cpp
  LIBS ocp_aircraft NLopt::nlopt
  TESTS test/nmpc_test.cpp test/controller_test.cpp
  BENCH bench/nmpc_bench.cpp
  BENCH_NAME nmpc_bench)

ocp_add_component(ocp_nmpc
  ADAPTER nmpc_component.cpp
  LIBS ocp_nmpc_core ocp_aircraft_io ocp_sr_spf_core
  TESTS test/nmpc_component_test.cpp)
