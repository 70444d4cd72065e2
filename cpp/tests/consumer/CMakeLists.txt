# A project outside quadform that uses an installed copy of it.
cmake_minimum_required(VERSION 3.18)
project(quadform_consumer LANGUAGES CXX)
find_package(quadform 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE quadform::quadform)
add_executable(consumer_sim sim.cpp)
target_link_libraries(consumer_sim PRIVATE quadform::sim)
