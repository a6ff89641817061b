// The Predictor and the physics fallback.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "convert.hpp"

namespace gohome::python {

using namespace gohome;

void bind_predictor(py::module_& m) {
  // ---- predictor -------------------------------------------------------------------------
  py::class_<PredictOptions>(m, "PredictOptions")
      .def(py::init<>())
      .def_readwrite("return_heatmap", &PredictOptions::return_heatmap)
      .def_readwrite("max_lane_distance", &PredictOptions::max_lane_distance)
      .def_readwrite("parked_speed", &PredictOptions::parked_speed)
      .def_readwrite("min_history", &PredictOptions::min_history)
      .def("validate", py::overload_cast<>(&PredictOptions::validate, py::const_))
      .def("validate", py::overload_cast<const ModelConfig&>(&PredictOptions::validate, py::const_),
           py::arg("config"));
  py::class_<Trajectory>(m, "Trajectory")
      .def_property_readonly("points", [](const Trajectory& t) { return matrix_to_np(t.points); })
      .def_readonly("probability", &Trajectory::probability);
  py::class_<Prediction>(m, "Prediction")
      .def_readonly("agent_id", &Prediction::agent_id)
      .def_readonly("fallback", &Prediction::fallback)
      .def_readonly("fallback_reason", &Prediction::fallback_reason)
      .def_readonly("frame", &Prediction::frame)
      .def_readonly("modes", &Prediction::modes)
      .def_readonly("heatmap", &Prediction::heatmap);
  py::class_<Predictor>(m, "Predictor")
      .def(py::init<const std::vector<std::string>&, const std::vector<double>&>(),
           py::arg("weights_paths"), py::arg("ensemble_weights") = std::vector<double>{})
      .def_property_readonly("config", &Predictor::config)
      .def("set_map", &Predictor::set_map)
      .def_property_readonly("graph", &Predictor::graph, py::return_value_policy::reference_internal)
      .def("predict", [](Predictor& p, const std::vector<Agent>& agents, double t_now,
                         const std::vector<int64_t>& ids, const PredictOptions& o) {
             return p.predict(agents, t_now, ids, o);
           }, py::arg("agents"), py::arg("t_now"), py::arg("target_ids"),
           py::arg("options") = PredictOptions{},
           "Predictions for every target; InputError when any agent fails the input checks.")
      .def("predict_or_reject", [](Predictor& p, const std::vector<Agent>& agents, double t_now,
                                   const std::vector<int64_t>& ids, const PredictOptions& o) {
             std::vector<Rejection> rejected;
             auto preds = p.predict(agents, t_now, ids, o, rejected);
             return py::make_tuple(std::move(preds), std::move(rejected));
           }, py::arg("agents"), py::arg("t_now"), py::arg("target_ids"),
           py::arg("options") = PredictOptions{},
           "(predictions, rejections): agents failing the input checks are left out of the scene "
           "and listed; bad targets get no prediction; the rest are served as without them.");

  m.def("physics_fallback", [](const AgentState& s, int k, int steps, double dt) {
    py::list out;
    for (const auto& mode : physics_fallback(s, k, steps, dt))
      out.append(py::make_tuple(matrix_to_np(mode.points), mode.probability));
    return out;
  });
}

}  // namespace gohome::python
