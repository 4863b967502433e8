# Controller (thesis Chapter 5).
#   twip_controller_design: design side in double precision (Eigen, SDPA).
#   twip_controller_runtime: what the firmware runs every 5 ms (float, no
#     heap, no exceptions, no Eigen), with the generated parameter header.

# SDPA from Debian's libsdpa-dev (scripts/bootstrap.sh) and what it links.
find_path(SDPA_INCLUDE_DIR sdpa_call.h REQUIRED)
find_library(SDPA_LIBRARY sdpa REQUIRED)
find_library(SDPA_DMUMPS dmumps_seq REQUIRED)
find_library(SDPA_MUMPS_COMMON mumps_common_seq REQUIRED)
find_library(SDPA_MPISEQ mpiseq_seq REQUIRED)
find_library(SDPA_PORD pord_seq REQUIRED)
find_package(BLAS REQUIRED)
find_package(LAPACK REQUIRED)
add_library(twip_sdpa INTERFACE)
target_include_directories(twip_sdpa SYSTEM INTERFACE ${SDPA_INCLUDE_DIR})
target_link_libraries(twip_sdpa INTERFACE ${SDPA_LIBRARY} ${SDPA_DMUMPS} ${SDPA_MUMPS_COMMON}
                      ${SDPA_PORD} ${SDPA_MPISEQ} LAPACK::LAPACK BLAS::BLAS gfortran pthread)

add_library(twip_controller_design STATIC
  dare.cc
  design.cc
  doa.cc
  reference_trajectory.cc
  sdp.cc
)
target_include_directories(twip_controller_design PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(twip_controller_design PUBLIC twip_model twip_trajectory_file Eigen3::Eigen
                      PRIVATE twip_sdpa twip_warnings)
target_sources(twip_controller_design PRIVATE codegen.cc)

# The runtime's generated parameter header: regenerated whenever the design
# code or its inputs change (the generator relinks), so a changed weight and
# `cmake --build` is all it takes.
add_executable(twip_controller_gen gen_runtime_header.cc)
target_link_libraries(twip_controller_gen PRIVATE twip_controller_design twip_warnings)
set(TWIP_CONTROLLER_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(TWIP_CONTROLLER_PARAMS_H ${TWIP_CONTROLLER_GEN_DIR}/controller/generated/runtime_params.h)
add_custom_command(
  OUTPUT ${TWIP_CONTROLLER_PARAMS_H}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TWIP_CONTROLLER_GEN_DIR}/controller/generated
  COMMAND twip_controller_gen ${TWIP_CONTROLLER_PARAMS_H}
  DEPENDS twip_controller_gen
  COMMENT "Generating controller/generated/runtime_params.h (LQRY gains, DoA sets)"
  VERBATIM)
add_custom_target(twip_controller_params DEPENDS ${TWIP_CONTROLLER_PARAMS_H})

add_library(twip_controller_runtime STATIC
  runtime/command_governor.cc
  runtime/guidance.cc
  ${TWIP_CONTROLLER_PARAMS_H}
)
add_dependencies(twip_controller_runtime twip_controller_params)
target_include_directories(twip_controller_runtime PUBLIC ${PROJECT_SOURCE_DIR}
                           ${TWIP_CONTROLLER_GEN_DIR})
target_link_libraries(twip_controller_runtime PRIVATE twip_warnings)
target_compile_options(twip_controller_runtime PRIVATE -fno-exceptions -fno-rtti)
