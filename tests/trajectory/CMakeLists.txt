# trajectory/ needs CasADi (cmake/TwipCasADi.cmake); without it there is nothing to test.
if(TARGET twip_trajectory)
  twip_add_gtest(trajectory_trajopt_test SOURCES trajopt_test.cc LIBS twip_trajectory)
  target_compile_definitions(trajectory_trajopt_test PRIVATE TWIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # One ctest test for the whole binary (not one per test case as
  # gtest_discover_tests would make): its fixture solves the small problem
  # once in SetUpTestSuite for all its checks.
  add_executable(trajectory_solve_test solve_test.cc)
  target_link_libraries(trajectory_solve_test PRIVATE twip_trajectory twip_warnings GTest::gtest
                        GTest::gtest_main)
  target_compile_definitions(trajectory_solve_test PRIVATE TWIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             TWIP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME trajectory_solve_test COMMAND trajectory_solve_test)
  set_tests_properties(trajectory_solve_test PROPERTIES TIMEOUT 300)
endif()
