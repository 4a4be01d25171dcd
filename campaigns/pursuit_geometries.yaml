# Experiment 3 from other geometries, in wind with moderate turbulence (the mission test
# TargetPursuit.EveryGeometryInWindAndTurbulenceTwoPassesWithinThreeMetres flies the same with
# a wind that changes with the seed): head-on, crossing at 90 deg, tail chase, abeam, a slower
# target crossing at 60 deg, 4 seeds each, in the test's strongest wind, 8 m/s, here from the west.
#   ocp campaign campaigns/pursuit_geometries.yaml
campaign: pursuit_geometries
description: five geometries in an 8 m/s wind with moderate turbulence, 4 seeds each
deployment: ../deployments/target_pursuit.yaml
set: [components.sim.params.wind.speed_mps=8, components.sim.params.wind.from_deg=270,
      components.sim.params.wind.turbulence=moderate]
matrix:
  seeds: {from: 1, count: 4}
  variants:
    - {name: head_on, set: [components.target.params.initial.north_m=1500, components.target.params.initial.east_m=150, components.target.params.initial.course_deg=175]}
    - {name: crossing, set: [components.target.params.initial.north_m=900, components.target.params.initial.east_m=-700, components.target.params.initial.course_deg=90]}
    - {name: tail_chase, set: [components.target.params.initial.north_m=500, components.target.params.initial.east_m=100, components.target.params.initial.course_deg=10]}
    - {name: abeam, set: [components.target.params.initial.north_m=0, components.target.params.initial.east_m=600, components.target.params.initial.course_deg=10]}
    - {name: crossing_60_slow, set: [components.target.params.initial.north_m=1000, components.target.params.initial.east_m=800, components.target.params.initial.course_deg=250, components.target.params.initial.speed_mps=10]}
criteria:
  - pursuit.passes >= 2
  - pursuit.pass1_miss_m <= 3
  - pursuit.pass2_miss_m <= 3
