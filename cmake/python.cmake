# Python bindings of the core. The extension module is written into
# training/gohome_training/ so that the editable install in .venv imports it.
find_package(Python3 COMPONENTS Interpreter Development QUIET)
find_package(pybind11 CONFIG QUIET)
file(GLOB GOHOME_PY_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/*.cpp)
if(pybind11_FOUND AND GOHOME_PY_SOURCES)
  pybind11_add_module(_core ${GOHOME_PY_SOURCES})
  target_link_libraries(_core PRIVATE gohome_sim)  # synthetic scenes are bound too
  set_target_properties(_core PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_SOURCE_DIR}/training/gohome_training)
  if(GOHOME_WITH_ROS)
    # The install space carries the training package (its readers feed map_loader and
    # scenario_player) with the extension, so its nodes never import from the checkout.
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/training/gohome_training
      DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION}
      PATTERN __pycache__ EXCLUDE PATTERN "_core*" EXCLUDE)
    install(TARGETS _core LIBRARY DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION}/gohome_training)
  endif()
elseif(NOT pybind11_FOUND)
  message(WARNING "pybind11 not found: Python bindings are not built (run make setup)")
endif()
