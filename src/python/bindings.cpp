// pybind11 module gohome_training._core: the C++ core as training, export and evaluation see it.
// One file per domain (bind_scene, bind_map, bind_model, bind_predictor, bind_sim); the
// conversions they share are in convert.hpp. The single scene-record conversion on the Python
// side lives in training/gohome_training/featurizer.py.
#include "convert.hpp"

using namespace gohome;
using namespace gohome::python;

PYBIND11_MODULE(_core, m) {
  m.doc() = "gohome C++ core (featurizer, lane graph, model, sampler, predictor, synthetic scenes)";

  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception<ConfigError>(m, "ConfigError", error.ptr());
  py::register_exception<WeightsError>(m, "WeightsError", error.ptr());
  py::register_exception<InputError>(m, "InputError", error.ptr());

  m.attr("FORMAT_VERSION") = kFormatVersion;
  m.attr("LANE_POINT_DIM") = kLanePointDim;
  m.attr("AGENT_STEP_DIM") = kAgentStepDim;
  m.attr("TARGET_STEP_DIM") = kTargetStepDim;
  m.attr("CELL_GEOM_DIM") = kCellGeomDim;
  m.attr("NUM_RELATIONS") = kNumRelations;
  py::tuple relation_names(kNumRelations);
  for (int r = 0; r < kNumRelations; ++r) relation_names[r] = kRelationNames[r];
  m.attr("RELATION_NAMES") = relation_names;
  m.attr("TIME_MATCH_TOLERANCE") = kTimeMatchTolerance;

  bind_scene(m);
  bind_map(m);
  bind_model(m);
  bind_predictor(m);
  bind_sim(m);
}
