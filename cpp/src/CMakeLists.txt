add_executable(quadform_sim1 sim1_main.cpp)
target_link_libraries(quadform_sim1 PRIVATE quadform::sim quadform_warnings)
