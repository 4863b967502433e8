# The Python package twip (docs/python.md): the nanobind extension
# twip._twip over the harness, built into build/python/twip/ beside copies
# of the pure-Python files of python/twip/, so that build/python is an
# importable package folder (scripts/build.sh puts it on the venv's path).
# It links the libmujoco the rest of the build uses, the one in the venv's
# `mujoco` wheel, so that one MuJoCo is in the process.
if(NOT Python_EXECUTABLE AND EXISTS ${PROJECT_SOURCE_DIR}/.venv/bin/python)
  set(Python_EXECUTABLE ${PROJECT_SOURCE_DIR}/.venv/bin/python)
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  message(STATUS "Python package: skipped (no Python with development headers: python3-dev)")
  return()
endif()
execute_process(COMMAND ${Python_EXECUTABLE} -m nanobind --cmake_dir
                OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _twip_nb
                ERROR_QUIET)
if(NOT _twip_nb EQUAL 0)
  message(STATUS "Python package: skipped (nanobind is not installed for ${Python_EXECUTABLE}; "
                 "scripts/bootstrap.sh installs it)")
  return()
endif()
find_package(nanobind CONFIG REQUIRED)
message(STATUS "Python package: ${Python_EXECUTABLE}, nanobind in ${nanobind_ROOT}")

nanobind_add_module(_twip NB_STATIC src/module.cc src/py_controllers.cc src/vector.cc src/rollout_bindings.cc
                    src/mujoco_bindings.cc src/design_bindings.cc)
target_link_libraries(_twip PRIVATE twip_studies)
target_compile_definitions(_twip PRIVATE TWIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET twip_render)  # twip.render_frames (needs OSMesa)
  target_sources(_twip PRIVATE src/render_bindings.cc)
  target_link_libraries(_twip PRIVATE twip_render)
  target_compile_definitions(_twip PRIVATE TWIP_HAVE_RENDER)
endif()
set(_twip_pkg ${CMAKE_CURRENT_BINARY_DIR}/twip)
set_target_properties(_twip PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_twip_pkg})

file(GLOB _twip_py RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/twip CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/twip/*.py)
set(_twip_py_out)
foreach(f ${_twip_py})
  add_custom_command(OUTPUT ${_twip_pkg}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/twip/${f} ${_twip_pkg}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/twip/${f})
  list(APPEND _twip_py_out ${_twip_pkg}/${f})
endforeach()
add_custom_target(twip_python ALL DEPENDS ${_twip_py_out} _twip)

# pip wheel . (pyproject.toml, scikit-build-core): the package with the
# extension, the plugin library and the data (mjcf/, scenarios/) inside,
# finding the `mujoco` wheel's libmujoco beside it in site-packages.
if(SKBUILD)
  set_target_properties(_twip twip_plugins PROPERTIES INSTALL_RPATH "$ORIGIN;$ORIGIN/../mujoco")
  install(TARGETS _twip twip_plugins LIBRARY DESTINATION twip)
  install(FILES ${_twip_py_out} DESTINATION twip)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/mjcf ${PROJECT_SOURCE_DIR}/scenarios DESTINATION twip/data)
endif()
