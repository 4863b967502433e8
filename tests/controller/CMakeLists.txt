twip_add_gtest(controller_design_test SOURCES design_test.cc LIBS twip_controller_design TIMEOUT 60)
twip_add_gtest(controller_doa_test SOURCES doa_test.cc LIBS twip_controller_design TIMEOUT 60)
twip_add_gtest(controller_runtime_test SOURCES runtime_test.cc LIBS twip_controller_runtime TIMEOUT 60)
twip_add_gtest(controller_codegen_test SOURCES codegen_test.cc
               LIBS twip_controller_design twip_controller_runtime TIMEOUT 60)
twip_add_gtest(controller_twin_loop_test SOURCES twin_loop_test.cc
               LIBS twip_sim TIMEOUT 120)
twip_add_gtest(controller_reference_test SOURCES reference_test.cc
               LIBS twip_controller_design twip_controller_runtime TIMEOUT 60)
target_compile_definitions(controller_twin_loop_test PRIVATE TWIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
