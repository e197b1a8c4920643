# The controller skeleton built against a generated folder through add_subdirectory().
#   cmake -S examples -B build && cmake --build build && ./build/controller 1000
# OSC_ROBOT_DIR: the generated folder (default ../generated/panda).
cmake_minimum_required(VERSION 3.10)
project(osc_controller_example LANGUAGES C)

set(OSC_ROBOT_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../generated/panda" CACHE PATH "a folder written by osc-codegen")
add_subdirectory(${OSC_ROBOT_DIR} robot)

add_executable(controller controller.c)
set_target_properties(controller PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_link_libraries(controller PRIVATE panda)
