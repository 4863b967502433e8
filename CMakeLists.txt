cmake_minimum_required(VERSION 3.22)
project(twip_twin VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings on for the project's own code (not for third-party headers).
add_library(twip_warnings INTERFACE)
target_compile_options(twip_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                               -Wno-unused-parameter)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(TwipMuJoCo)   # defines mujoco::mujoco
include(TwipCasADi)   # casadi::casadi with IPOPT (trajectory/), if installed
include(TwipRuntimeLibrary)  # twip_runtime_library(): firmware-side library + generated header
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

# Where the MJCF models live; compiled into tests and tools so they run from
# any working directory.
set(TWIP_MJCF_DIR ${PROJECT_SOURCE_DIR}/mjcf)

enable_testing()
include(GoogleTest)

find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

# Folders in dependency order (DESIGN.md); each appears when its code does.
foreach(dir model controller estimator trajectory firmware plugins assets sim render apps tests bench)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
