# Test support shared by every GoogleTest suite (clutterfly_add_test() links it): ThrowMessage,
# ExpectThrowsWith, RandomMatrix, BoxPoints, TempDirectory (test_utils.h) and the reference
# Crazyflie (crazyflie.h, header-only; its users link clutterfly::model themselves).
add_library(clutterfly_testing STATIC test_utils.cc)
add_library(clutterfly::testing ALIAS clutterfly_testing)
target_compile_features(clutterfly_testing PUBLIC cxx_std_20)
target_include_directories(clutterfly_testing PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
target_compile_options(clutterfly_testing PRIVATE ${CLUTTERFLY_WARNINGS})
target_link_libraries(clutterfly_testing PUBLIC Eigen3::Eigen GTest::gtest)
