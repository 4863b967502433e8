# Energy-optimal trajectories (thesis Chapter 4): problem files, the two-stage
# CasADi/IPOPT optimizer, trajectory files, repeat/slice, power analysis.

# Problem and trajectory files (read by the controller checks, `twip
# experiment` and `twip run`): no CasADi, so everything that only reads a
# trajectory builds and links without it.
add_library(twip_trajectory_file STATIC problem.cc trajectory_file.cc)
target_include_directories(twip_trajectory_file PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_trajectory_file
  PUBLIC twip_model nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE twip_warnings)

# The solved reference trajectory is kept xz-compressed in the repository
# (4.2 MB as text, 1.5 MB as .xz); configuring unpacks it beside its archive
# as trajectory/reference/reference.csv (git-ignored), where scenarios, tests
# and docs name it, and again whenever the archive is newer.
set(TWIP_REFERENCE_CSV ${CMAKE_CURRENT_SOURCE_DIR}/reference/reference.csv)
if(NOT EXISTS ${TWIP_REFERENCE_CSV} OR ${TWIP_REFERENCE_CSV}.xz IS_NEWER_THAN ${TWIP_REFERENCE_CSV})
  find_program(TWIP_XZ xz)
  if(NOT TWIP_XZ)
    message(FATAL_ERROR "xz not found: it unpacks ${TWIP_REFERENCE_CSV}.xz; install xz-utils "
                        "(scripts/bootstrap.sh does)")
  endif()
  execute_process(COMMAND ${TWIP_XZ} -dc ${TWIP_REFERENCE_CSV}.xz
                  OUTPUT_FILE ${TWIP_REFERENCE_CSV}.part RESULT_VARIABLE xz_status)
  if(NOT xz_status EQUAL 0)
    message(FATAL_ERROR "cannot unpack ${TWIP_REFERENCE_CSV}.xz (xz: ${xz_status})")
  endif()
  file(RENAME ${TWIP_REFERENCE_CSV}.part ${TWIP_REFERENCE_CSV})
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${TWIP_REFERENCE_CSV}.xz)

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
target_include_directories(twip_trajectory PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_trajectory
  PUBLIC twip_trajectory_file twip_model nlohmann_json::nlohmann_json Eigen3::Eigen casadi::casadi
  PRIVATE twip_warnings ${CMAKE_DL_LIBS})
