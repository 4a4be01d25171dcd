# components/sr_esmf: the square-root extended set-membership filter (README.md): the generic
# SrEsmf, its set kernels, the interval remainder bounds and the aircraft model; adapter
# ocp.sr_esmf.SrEsmf.
ocp_add_core(ocp_sr_esmf_core
  SOURCES set_kernels.cpp sr_esmf.cpp aircraft_esmf_model.cpp aircraft_set_estimator.cpp
  LIBS ocp_sensors ocp_aircraft ocp_wind
  TESTS test/set_kernels_test.cpp test/sr_esmf_test.cpp test/remainder_test.cpp
        test/aircraft_esmf_test.cpp test/aircraft_set_estimator_test.cpp
  BENCH bench/esmf_bench.cpp
  BENCH_NAME esmf_bench)

ocp_add_component(ocp_sr_esmf
  ADAPTER sr_esmf_component.cpp
  LIBS ocp_sr_esmf_core ocp_aircraft_io
  TESTS test/sr_esmf_component_test.cpp)
