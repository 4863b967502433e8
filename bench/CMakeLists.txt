# Benchmarks are built with the project but not run by the test suite:
#   build/bench/physics_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
add_executable(physics_bench physics_bench.cc)
target_link_libraries(physics_bench PRIVATE twip_sim benchmark::benchmark twip_warnings)
target_compile_definitions(physics_bench PRIVATE TWIP_MJCF_DIR="${TWIP_MJCF_DIR}")

# Cost per firmware step under callgrind (docs/performance.md): the firmware on
# a synthetic HAL, steps split by kind (plain, Nelder-Mead, post-outage clump).
add_executable(firmware_step_cost firmware_step_cost.cc)
target_link_libraries(firmware_step_cost PRIVATE twip_firmware twip_link twip_warnings)

# The estimator's design (the DARE in quad precision), docs/performance.md.
add_executable(design_bench design_bench.cc)
target_link_libraries(design_bench PRIVATE twip_estimator_design benchmark::benchmark twip_warnings)
