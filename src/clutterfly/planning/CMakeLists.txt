# The planner: assignment of pieces to regions (tight formulation, own branch-and-bound),
# polish, certificate, and the top-level API.
clutterfly_add_module(planning
  SOURCES
    region_graph.cc
    assignment.cc
    certificate.cc
    safety_certificate.cc
    planner.cc
    pipeline.cc
  DEPS clutterfly::geometry clutterfly::environment clutterfly::regions clutterfly::trajectory
       clutterfly::optimization clutterfly::sos)

clutterfly_add_test(planning_test
  SOURCES
    test/assignment_test.cc
    test/certificate_test.cc
  DEPS clutterfly::planning)

clutterfly_add_test(planner_pipeline_test
  SOURCES test/planner_test.cc
  DEPS clutterfly::planning)
