# MuJoCo engine plugins of the twin. A shared library, so that MuJoCo tools can
# load it too (mj_loadPluginLibrary); loading it registers the plugins.
add_library(twip_plugins SHARED
  register.cc dc_motor.cc wheel_friction.cc motor_circuit.cc plugin_config.cc
  imu_sensor.cc encoder_sensor.cc sensor_chain.cc)
target_include_directories(twip_plugins PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_plugins PUBLIC mujoco::mujoco PRIVATE twip_warnings)
