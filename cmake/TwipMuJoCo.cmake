# Finds the MuJoCo C SDK and defines the imported target mujoco::mujoco.
#
# Order:
#  1. an installed MuJoCo given with -Dmujoco_DIR=... (its mujocoConfig.cmake);
#  2. the pinned wheel in the project's .venv (scripts/bootstrap.sh), whose
#     package folder holds include/mujoco and libmujoco.so.<version>;
#  3. MUJOCO_ROOT=<folder with include/ and libmujoco.so*>;
#  building a wheel (pyproject.toml), the `mujoco` package of the build's Python.
file(STRINGS ${PROJECT_SOURCE_DIR}/scripts/versions.env _twip_versions REGEX "^MUJOCO_VERSION=")
string(REGEX REPLACE "^MUJOCO_VERSION=" "" TWIP_MUJOCO_VERSION "${_twip_versions}")

if(mujoco_DIR)
  find_package(mujoco REQUIRED CONFIG)
  if(NOT TARGET mujoco::mujoco)
    message(FATAL_ERROR "mujoco_DIR=${mujoco_DIR} did not define mujoco::mujoco")
  endif()
  message(STATUS "MuJoCo: installed package from ${mujoco_DIR}")
  return()
endif()

if(NOT MUJOCO_ROOT AND SKBUILD AND Python_EXECUTABLE)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import os, mujoco; print(os.path.dirname(mujoco.__file__))"
                  OUTPUT_VARIABLE MUJOCO_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
if(NOT MUJOCO_ROOT)
  file(GLOB _twip_mj_candidates
       ${PROJECT_SOURCE_DIR}/.venv/lib/python3*/site-packages/mujoco)
  list(LENGTH _twip_mj_candidates _n)
  if(_n EQUAL 0)
    message(FATAL_ERROR
      "MuJoCo not found. Run scripts/bootstrap.sh (installs mujoco==${TWIP_MUJOCO_VERSION} "
      "into .venv/), or pass -Dmujoco_DIR=<installed MuJoCo>/lib/cmake/mujoco, "
      "or -DMUJOCO_ROOT=<folder with include/mujoco and libmujoco.so>.")
  endif()
  list(GET _twip_mj_candidates 0 MUJOCO_ROOT)
endif()

file(GLOB _twip_mj_lib ${MUJOCO_ROOT}/libmujoco.so.* ${MUJOCO_ROOT}/lib/libmujoco.so*)
if(NOT _twip_mj_lib OR NOT EXISTS ${MUJOCO_ROOT}/include/mujoco/mujoco.h)
  message(FATAL_ERROR "MUJOCO_ROOT=${MUJOCO_ROOT} has no include/mujoco/mujoco.h or libmujoco.so*")
endif()
list(GET _twip_mj_lib 0 _twip_mj_lib)
add_library(mujoco::mujoco SHARED IMPORTED GLOBAL)
set_target_properties(mujoco::mujoco PROPERTIES
  IMPORTED_LOCATION ${_twip_mj_lib}
  INTERFACE_INCLUDE_DIRECTORIES ${MUJOCO_ROOT}/include)
if(NOT _twip_mj_lib MATCHES "${TWIP_MUJOCO_VERSION}")
  message(WARNING "MuJoCo at ${_twip_mj_lib} is not the pinned ${TWIP_MUJOCO_VERSION}")
endif()
message(STATUS "MuJoCo: ${_twip_mj_lib}")
