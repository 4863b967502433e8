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
target_include_directories(twip_controller_design PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_controller_design PUBLIC twip_model twip_trajectory_file Eigen3::Eigen
                      PRIVATE twip_sdpa twip_warnings)
target_sources(twip_controller_design PRIVATE codegen.cc codegen_text.cc)

twip_runtime_library(controller
  GENERATOR gen_runtime_header.cc
  DESIGN twip_controller_design
  COMMENT "LQRY gains, DoA sets"
  SOURCES runtime/command_governor.cc runtime/guidance.cc)
