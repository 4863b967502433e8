# Energy-optimal trajectories (thesis Chapter 4): problem files, the two-stage
# CasADi/IPOPT optimizer, trajectory files, repeat/slice, power analysis.

# Problem and trajectory files (read by the controller checks, `twip
# experiment` and `twip run`): no CasADi, so everything that only reads a
# trajectory builds and links without it.
add_library(twip_trajectory_file STATIC problem.cc trajectory_file.cc)
target_include_directories(twip_trajectory_file PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(twip_trajectory_file
  PUBLIC twip_model nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE twip_warnings)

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
  symbolic.cc
)
target_include_directories(twip_trajectory PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(twip_trajectory
  PUBLIC twip_trajectory_file twip_model nlohmann_json::nlohmann_json Eigen3::Eigen casadi::casadi
  PRIVATE twip_warnings)
