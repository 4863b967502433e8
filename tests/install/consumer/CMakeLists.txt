# A project of a twip user: find_package(twip) from an installed prefix and a
# program linked against twip::twip (tests/install/install_test.sh builds it).
cmake_minimum_required(VERSION 3.22)
project(twip_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(twip 0.1 REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE twip::twip)
target_compile_definitions(consumer PRIVATE TWIP_DATA_DIR="${twip_DATA_DIR}"
                                            TWIP_MJCF_DIR="${twip_MJCF_DIR}")
