# trajectory/ needs CasADi (cmake/TwipCasADi.cmake); without it there is nothing to test.
if(TARGET twip_trajectory)
  twip_add_gtest(trajectory_trajopt_test SOURCES trajopt_test.cc LIBS twip_trajectory TIMEOUT 1800)
  target_compile_definitions(trajectory_trajopt_test PRIVATE TWIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
