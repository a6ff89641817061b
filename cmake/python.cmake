# Python bindings of the core, the extension module gohome_training._core. Two builds make it:
#  - the Python package's own (scikit-build-core, training/pyproject.toml: SKBUILD is set), for
#    `pip install ./training` and the editable install of `make build`; it installs the module
#    with the package data (configs, the bundled model) into the wheel, component "python";
#  - the catkin build, for the install space: the training package's sources and the module go
#    to the install space's Python folder, where map_loader and scenario_player import them.
# Neither writes into the source tree.
find_package(Python3 COMPONENTS Interpreter Development QUIET)
find_package(pybind11 CONFIG QUIET)
file(GLOB GOHOME_PY_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/*.cpp)
if(pybind11_FOUND AND GOHOME_PY_SOURCES)
  pybind11_add_module(_core ${GOHOME_PY_SOURCES})
  target_link_libraries(_core PRIVATE gohome_sim)  # synthetic scenes are bound too
  if(SKBUILD)
    # The module finds the core beside it ($ORIGIN), and glibc's loader the core's best level
    # under glibc-hwcaps/ there. DT_RPATH, not RUNPATH: a RUNPATH comes after LD_LIBRARY_PATH,
    # where a sourced catkin workspace puts its own (other) build of libgohome_core.so.
    set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN")
    target_link_options(_core PRIVATE "LINKER:--disable-new-dtags")
    install(TARGETS _core LIBRARY DESTINATION gohome_training COMPONENT python)
    install(TARGETS gohome_core LIBRARY DESTINATION gohome_training COMPONENT python)
    foreach(level ${GOHOME_HWCAPS_LEVELS})
      string(REPLACE "-" "_" id ${level})
      install(TARGETS gohome_core_${id} LIBRARY DESTINATION gohome_training/glibc-hwcaps/${level}
              COMPONENT python)
    endforeach()
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/training/configs/ DESTINATION gohome_training/configs
      COMPONENT python)
    install(FILES ${PROJECT_SOURCE_DIR}/models/gohome_interaction.safetensors
      ${PROJECT_SOURCE_DIR}/models/MODEL_CARD.md DESTINATION gohome_training/models COMPONENT python)
  elseif(GOHOME_WITH_ROS)
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/training/gohome_training
      DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION}
      PATTERN __pycache__ EXCLUDE PATTERN "_core*" EXCLUDE)
    install(TARGETS _core LIBRARY DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION}/gohome_training)
  endif()
elseif(NOT pybind11_FOUND)
  message(WARNING "pybind11 not found: Python bindings are not built (run make setup)")
endif()
