# cmake --install build --prefix P:
#   P/bin/twip                      the tool (finds P/share/twip, apps/paths.h)
#   P/lib/libtwip_plugins.so        the MuJoCo plugins (mj_loadPluginLibrary)
#   P/lib/libtwip_*.a               the libraries of the public API
#   P/include/twip/...              their headers, laid out as in the source tree
#   P/share/twip/{mjcf,scenarios,trajectory/reference,scripts}
#   P/lib/cmake/twip/               find_package(twip): the target twip::twip
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The libraries of the public API: the twin, the harness and its runs, the
# firmware and its protocol, the analytic model, controller and estimator
# design and runtimes, trajectory files. twip::twip links them all.
set(_twip_exported
  twip_warnings twip_model twip_sdpa twip_controller_design twip_controller_runtime
  twip_estimator_design twip_estimator_runtime twip_firmware_protocol twip_firmware
  twip_trajectory_file twip_plugins twip_link twip_twin twip_harness twip_studies twip_sim)
add_library(twip_all INTERFACE)
target_link_libraries(twip_all INTERFACE twip_sim twip_firmware twip_model twip_controller_design
                      twip_estimator_design twip_plugins)
set_target_properties(twip_all PROPERTIES EXPORT_NAME twip)
add_library(twip::twip ALIAS twip_all)

install(TARGETS ${_twip_exported} twip_all EXPORT twipTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# MuJoCo as this build found it: the installed tool runs against it, and the
# consumer's find_package(twip) defines mujoco::mujoco from the same library
# unless it already has one.
get_target_property(TWIP_MUJOCO_LIBRARY mujoco::mujoco IMPORTED_LOCATION)
if(NOT TWIP_MUJOCO_LIBRARY)
  get_target_property(TWIP_MUJOCO_LIBRARY mujoco::mujoco IMPORTED_LOCATION_RELEASE)
endif()
get_target_property(TWIP_MUJOCO_INCLUDE mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
get_filename_component(_twip_mujoco_dir ${TWIP_MUJOCO_LIBRARY} DIRECTORY)
# The tool finds libtwip_plugins.so in its prefix and libmujoco.so where it
# was linked from (the mujoco wheel's folder).
set_target_properties(twip PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};${_twip_mujoco_dir}")
set_target_properties(twip_plugins PROPERTIES INSTALL_RPATH "${_twip_mujoco_dir}")
install(TARGETS twip RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

set(_twip_inc ${CMAKE_INSTALL_INCLUDEDIR}/twip)
foreach(dir model controller estimator firmware plugins sim trajectory)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${_twip_inc}/${dir}
          FILES_MATCHING PATTERN "*.h" PATTERN "mcu" EXCLUDE)
endforeach()
get_property(_twip_gen GLOBAL PROPERTY TWIP_GENERATED_INCLUDE_DIRS)
foreach(dir ${_twip_gen})
  install(DIRECTORY ${dir}/ DESTINATION ${_twip_inc} FILES_MATCHING PATTERN "*.h")
endforeach()

set(_twip_share ${CMAKE_INSTALL_DATADIR}/twip)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/mjcf/ DESTINATION ${_twip_share}/mjcf
        PATTERN "README.md" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${_twip_share}/scenarios)
install(FILES ${PROJECT_SOURCE_DIR}/trajectory/reference/reference.csv DESTINATION ${_twip_share}/trajectory/reference)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/ DESTINATION ${_twip_share}/scripts
        FILES_MATCHING PATTERN "*.py")

set(_twip_cmake ${CMAKE_INSTALL_LIBDIR}/cmake/twip)
install(EXPORT twipTargets NAMESPACE twip:: DESTINATION ${_twip_cmake})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/twipConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/twipConfig.cmake
                              INSTALL_DESTINATION ${_twip_cmake}
                              PATH_VARS _twip_share)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/twipConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/twipConfig.cmake ${PROJECT_BINARY_DIR}/twipConfigVersion.cmake
        DESTINATION ${_twip_cmake})
