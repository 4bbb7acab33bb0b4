# A separate project that uses an installed masslab through find_package(masslab): the packaging test.
cmake_minimum_required(VERSION 3.25)
project(masslab_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(masslab 0.1 REQUIRED CONFIG)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE masslab::compare)
