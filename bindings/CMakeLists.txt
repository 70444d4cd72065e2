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
install(TARGETS _core DESTINATION quadform)
