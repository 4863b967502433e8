# Finds CasADi's C++ API (with its IPOPT plugin) and provides the imported
# target casadi::casadi. Sets TWIP_HAVE_CASADI (ON when found).
#
# Order:
#  1. an installed CasADi given with -Dcasadi_DIR=<dir of casadi-config.cmake>;
#  2. the pinned wheel in the project's .venv (scripts/bootstrap.sh, version in
#     scripts/versions.env). Its package folder holds include/casadi,
#     libcasadi.so, the plugins (libcasadi_nlpsol_ipopt.so, libipopt.so,
#     MUMPS) and a relocatable cmake/casadi-config.cmake, which is used as is:
#     it carries the compile definitions the library was built with
#     (CASADI_WITH_THREADSAFE_SYMBOLICS changes class layouts).
#
# CasADi loads solver plugins (libcasadi_nlpsol_ipopt.so) with dlopen at run
# time and searches the folder of libcasadi.so itself, so the executables only
# need to find libcasadi.so: that folder goes into their RPATH through the
# target's INTERFACE_LINK_OPTIONS. tests/trajectory checks that the IPOPT
# plugin loads. Without CasADi, trajectory/ is left out of the build with a
# warning (the rest of the twin does not need it).
file(STRINGS ${PROJECT_SOURCE_DIR}/scripts/versions.env _twip_casadi_versions
     REGEX "^CASADI_VERSION=")
string(REGEX REPLACE "^CASADI_VERSION=" "" TWIP_CASADI_VERSION "${_twip_casadi_versions}")

set(TWIP_HAVE_CASADI OFF)
if(NOT casadi_DIR)
  file(GLOB _twip_casadi_candidates
       ${PROJECT_SOURCE_DIR}/.venv/lib/python3*/site-packages/casadi/cmake/casadi-config.cmake)
  list(LENGTH _twip_casadi_candidates _n)
  if(_n EQUAL 0)
    message(WARNING
      "CasADi not found: trajectory/ (twip trajopt) is not built. Run scripts/bootstrap.sh "
      "(installs casadi==${TWIP_CASADI_VERSION} into .venv/), or pass "
      "-Dcasadi_DIR=<folder with casadi-config.cmake>.")
    return()
  endif()
  list(GET _twip_casadi_candidates 0 _twip_casadi_cfg)
  get_filename_component(_twip_casadi_cfgdir ${_twip_casadi_cfg} DIRECTORY)
  set(casadi_DIR ${_twip_casadi_cfgdir} CACHE PATH "folder of casadi-config.cmake" FORCE)
endif()

find_package(casadi REQUIRED CONFIG)
if(NOT TARGET casadi::casadi)
  message(FATAL_ERROR "casadi_DIR=${casadi_DIR} did not define casadi::casadi")
endif()
get_target_property(_twip_casadi_lib casadi::casadi IMPORTED_LOCATION_RELEASE)
if(NOT _twip_casadi_lib)
  get_target_property(_twip_casadi_lib casadi::casadi IMPORTED_LOCATION)
endif()
get_filename_component(TWIP_CASADI_LIBDIR "${_twip_casadi_lib}" DIRECTORY)
if(NOT EXISTS ${TWIP_CASADI_LIBDIR}/libcasadi_nlpsol_ipopt.so)
  message(FATAL_ERROR "CasADi at ${TWIP_CASADI_LIBDIR} has no IPOPT plugin libcasadi_nlpsol_ipopt.so")
endif()
get_target_property(_twip_casadi_inc casadi::casadi INTERFACE_INCLUDE_DIRECTORIES)
file(STRINGS ${_twip_casadi_inc}/casadi/config.h _twip_casadi_have
     REGEX "define CASADI_VERSION_STRING")
if(NOT _twip_casadi_have MATCHES "\"${TWIP_CASADI_VERSION}\"")
  message(WARNING "CasADi at ${TWIP_CASADI_LIBDIR} is not the pinned ${TWIP_CASADI_VERSION}")
endif()
# Third-party headers: keep the project's warnings off them.
set_property(TARGET casadi::casadi PROPERTY INTERFACE_SYSTEM_INCLUDE_DIRECTORIES ${_twip_casadi_inc})
set_property(TARGET casadi::casadi APPEND PROPERTY INTERFACE_LINK_OPTIONS
             "LINKER:-rpath,${TWIP_CASADI_LIBDIR}")
set(TWIP_HAVE_CASADI ON)
message(STATUS "CasADi ${TWIP_CASADI_VERSION}: ${_twip_casadi_lib}")
