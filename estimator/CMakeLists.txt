# State estimation (thesis Chapters 6 and 7).
#   twip_estimator_design: design side in double precision (Eigen; the DARE
#     solver of controller/).
#   twip_estimator_runtime: what the firmware runs every 5 ms (float, no heap,
#     no exceptions, no Eigen): CQLKF, clock parameter estimation, with the
#     generated parameter header.

add_library(twip_estimator_design STATIC design.cc codegen.cc)
target_include_directories(twip_estimator_design PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_estimator_design PUBLIC twip_model twip_controller_design Eigen3::Eigen
                      PRIVATE twip_warnings)

twip_runtime_library(estimator
  GENERATOR gen_runtime_header.cc
  DESIGN twip_estimator_design
  COMMENT "CQLKF gains, SG weights"
  SOURCES runtime/cqlkf.cc runtime/clock_estimator.cc runtime/nelder_mead.cc)
