clutterfly_add_module(geometry
  SOURCES lp.cc closest_point.cc convex_hull.cc hpolytope.cc vpolytope.cc ellipsoid.cc aabb_tree.cc
          convex_decomposition.cc
  DEPS Qhull::qhull_r_c)

clutterfly_add_test(geometry_test
  SOURCES test/lp_test.cc test/closest_point_test.cc test/hpolytope_test.cc
          test/vpolytope_test.cc test/ellipsoid_test.cc test/aabb_tree_test.cc
          test/convex_decomposition_test.cc
  DEPS clutterfly::geometry)
