add_library(twip_sim STATIC load.cc twin.cc open_loop.cc bench.cc mujoco_linearize.cc validate.cc)
target_include_directories(twip_sim PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_sim PUBLIC twip_plugins twip_model mujoco::mujoco PRIVATE twip_warnings)
# Tracker, PC link, robot clock, the PC's side of the serial protocol
# (firmware/protocol.h), delay statistics (pure C++), and the sensor runs of
# `twip sensors` (scenario files).
add_library(twip_link STATIC tracker.cc pc_link.cc control_sender.cc delay_stats.cc link_study.cc)
target_include_directories(twip_link PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_link PUBLIC twip_firmware_protocol PRIVATE twip_warnings)
target_sources(twip_sim PRIVATE scenario.cc sensor_run.cc)
target_link_libraries(twip_sim PUBLIC twip_link nlohmann_json::nlohmann_json)
# Closed loop with ideal state feedback (controller tests before the firmware exists).
target_sources(twip_sim PRIVATE ideal_loop.cc)
# Issue 7: the firmware's host HAL and the closed-loop run (`twip run`).
target_sources(twip_sim PRIVATE firmware_hal.cc run.cc run_trace.cc trajectory_ref.cc clock_log.cc clock_data.cc)
target_link_libraries(twip_sim PUBLIC twip_firmware twip_estimator_design twip_trajectory_file)
# Issue 10: batch rollouts over randomized robots (`twip rollout`, docs/rollout.md).
# The robot parameter table (sim/robot.h): scenarios' "robot", rollout's randomization.
target_sources(twip_sim PRIVATE robot.cc rollout.cc)
# Issue 6: the estimator tuning of thesis 6.3.6 on the rollouts (`twip tune`).
target_sources(twip_sim PRIVATE tune.cc)
# The controller experiments of Sections 5.7.2 and 5.8.5 with ideal state
# feedback (`twip experiment`, tests/controller/twin_loop_test.cc).
add_library(twip_control_experiment STATIC control_experiment.cc)
target_link_libraries(twip_control_experiment PUBLIC twip_sim twip_controller_design
                      twip_controller_runtime PRIVATE twip_warnings)
