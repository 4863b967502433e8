twip_add_gtest(estimator_design_test SOURCES design_test.cc LIBS twip_estimator_design TIMEOUT 60)
twip_add_gtest(estimator_runtime_test SOURCES filters_test.cc nelder_mead_test.cc cqlkf_test.cc
               clock_estimator_test.cc
               LIBS twip_estimator_runtime twip_estimator_design twip_trajectory_file TIMEOUT 60)
target_compile_definitions(estimator_runtime_test PRIVATE TWIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
