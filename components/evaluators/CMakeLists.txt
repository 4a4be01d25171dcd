# components/evaluators: components that measure a run while it runs (README.md,
# docs/evaluation.md): the cores (popup_evaluator.hpp, the summary file), adapters ocp.eval.*.
ocp_add_core(ocp_evaluators_core
  SOURCES popup_evaluator.cpp pursuit_evaluator.cpp derivatives_evaluator.cpp settling_evaluator.cpp summary.cpp
  LIBS ocp_aircraft ocp_sr_spf_core
  TESTS test/popup_evaluator_test.cpp test/pursuit_evaluator_test.cpp test/derivatives_evaluator_test.cpp
        test/settling_evaluator_test.cpp)

ocp_add_component(ocp_evaluators
  ADAPTER evaluators_component.cpp
  LIBS ocp_evaluators_core ocp_aircraft_io)
