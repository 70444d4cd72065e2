find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

python_add_library(_core MODULE
  module.cpp
  adrc.cpp
  plant.cpp
  control.cpp
  sim.cpp
  formation.cpp
  WITH_SOABI)
target_link_libraries(_core PRIVATE quadform::sim quadform_warnings pybind11::headers)
target_compile_definitions(_core PRIVATE QUADFORM_VERSION="${PROJECT_VERSION}")
if(QUADFORM_UNITY_BUILD)  # two groups of about equal compile time (by each file's cost alone)
  set_target_properties(_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(module.cpp plant.cpp formation.cpp PROPERTIES UNITY_GROUP plant_and_formation)
  set_source_files_properties(adrc.cpp control.cpp sim.cpp PROPERTIES UNITY_GROUP control_and_simulations)
endif()
install(TARGETS _core DESTINATION quadform)
