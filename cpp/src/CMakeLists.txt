add_executable(quadform_sim1 sim1_main.cpp)
target_link_libraries(quadform_sim1 PRIVATE quadform::quadform quadform_warnings)
