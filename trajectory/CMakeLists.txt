# Energy-optimal trajectories (thesis Chapter 4): problem files, the two-stage
# CasADi/IPOPT optimizer, trajectory files, repeat/slice, power analysis.
if(NOT TWIP_HAVE_CASADI)
  message(WARNING "trajectory/: CasADi not found (cmake/TwipCasADi.cmake); not built")
  return()
endif()
# symbolic.cc and optimizer.cc are the only translation units with CasADi's
# (heavy) headers.
add_library(twip_trajectory STATIC
  check.cc
  nlp.cc
  optimizer.cc
  problem.cc
  symbolic.cc
  trajectory_file.cc
)
target_include_directories(twip_trajectory PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(twip_trajectory
  PUBLIC twip_model nlohmann_json::nlohmann_json Eigen3::Eigen casadi::casadi
  PRIVATE twip_warnings)
