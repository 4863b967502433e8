# Emulated IMU and encoders, tracker, PC link, clock.
find_package(Threads REQUIRED)
twip_add_gtest(sensor_chain_test SOURCES chain_test.cc LIBS twip_plugins TIMEOUT 60)
twip_add_gtest(sensor_plugin_test SOURCES plugin_test.cc LIBS twip_test_fixture Threads::Threads TIMEOUT 120)
twip_add_gtest(sensor_link_test SOURCES link_test.cc LIBS twip_studies TIMEOUT 120)
twip_add_gtest(sensor_scenario_test SOURCES scenario_test.cc LIBS twip_sim nlohmann_json::nlohmann_json TIMEOUT 120)
twip_add_gtest(sensor_cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json TIMEOUT 120)
target_compile_definitions(sensor_cli_test PRIVATE TWIP_EXE="$<TARGET_FILE:twip>"
                                                   TWIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(sensor_cli_test twip)
