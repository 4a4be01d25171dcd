# components/spp: the streamline path planner (README.md): the flow field of eqs. 26-29, the
# path recursion of eq. 30, the clearance guard, the planner, the pursuit helper of eq. 36 and
# terminal guidance; adapter ocp.spp.Spp.
ocp_add_core(ocp_spp_core
  SOURCES streamline.cpp guard.cpp pursuit.cpp planner.cpp guidance.cpp
  LIBS Eigen3::Eigen
  TESTS test/streamline_test.cpp test/guard_test.cpp test/planner_test.cpp test/pursuit_test.cpp
        test/leak_test.cpp test/guidance_test.cpp
  BENCH bench/spp_bench.cpp)

ocp_add_component(ocp_spp
  ADAPTER spp_component.cpp
  LIBS ocp_spp_core
  TESTS test/spp_component_test.cpp)
