// Model config, poses, lanelets, agents and scenes.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "convert.hpp"

namespace gohome::python {

using namespace gohome;

namespace {

// ModelConfig: the network's sizes and the sampler's defaults.
void bind_config(py::module_& m) {
  py::class_<ModelConfig>(m, "ModelConfig")
      .def(py::init<>())
      .def_static("from_json", &ModelConfig::from_json)
      .def("to_json", &ModelConfig::to_json)
      .def("validate", &ModelConfig::validate)
      .def_property_readonly("raster_rows", &ModelConfig::raster_rows)
      .def_property_readonly("raster_cols", &ModelConfig::raster_cols)
      .def_property_readonly("raster_cells", &ModelConfig::raster_cells)
      .def_property_readonly("heatmap_pixels", &ModelConfig::heatmap_pixels)
      .def_readwrite("format_version", &ModelConfig::format_version)
      .def_readwrite("channels", &ModelConfig::channels)
      .def_readwrite("lane_frame", &ModelConfig::lane_frame)
      .def_readwrite("num_heads", &ModelConfig::num_heads)
      .def_readwrite("hist_steps", &ModelConfig::hist_steps)
      .def_readwrite("future_steps", &ModelConfig::future_steps)
      .def_readwrite("dt", &ModelConfig::dt)
      .def_readwrite("input_range", &ModelConfig::input_range)
      .def_readwrite("max_lanes", &ModelConfig::max_lanes)
      .def_readwrite("max_agents", &ModelConfig::max_agents)
      .def_readwrite("lane_points", &ModelConfig::lane_points)
      .def_readwrite("lane_split_length", &ModelConfig::lane_split_length)
      .def_readwrite("lane_max_width", &ModelConfig::lane_max_width)
      .def_readwrite("raster_length", &ModelConfig::raster_length)
      .def_readwrite("raster_width", &ModelConfig::raster_width)
      .def_readwrite("raster_resolution", &ModelConfig::raster_resolution)
      .def_readwrite("raster_channels", &ModelConfig::raster_channels)
      .def_readwrite("cell_hidden", &ModelConfig::cell_hidden)
      .def_readwrite("heatmap_rows", &ModelConfig::heatmap_rows)
      .def_readwrite("heatmap_cols", &ModelConfig::heatmap_cols)
      .def_readwrite("heatmap_resolution", &ModelConfig::heatmap_resolution)
      .def_readwrite("heatmap_origin_x", &ModelConfig::heatmap_origin_x)
      .def_readwrite("heatmap_origin_y", &ModelConfig::heatmap_origin_y)
      .def_readwrite("top_k", &ModelConfig::top_k)
      .def_readwrite("sampler_radius", &ModelConfig::sampler_radius)
      .def_readwrite("sampler_mean_shift_steps", &ModelConfig::sampler_mean_shift_steps)
      .def_readwrite("num_modes", &ModelConfig::num_modes)
      .def_readwrite("mlp_hidden", &ModelConfig::mlp_hidden)
      .def_readwrite("feature_scale", &ModelConfig::feature_scale)
      .def_readwrite("classes", &ModelConfig::classes);
}

// Poses, lanelets and agent classes.
void bind_map_elements(py::module_& m) {
  py::class_<Pose2>(m, "Pose2")
      .def(py::init([](double x, double y, double yaw) { return Pose2{x, y, yaw}; }),
           py::arg("x") = 0.0, py::arg("y") = 0.0, py::arg("yaw") = 0.0)
      .def_readwrite("x", &Pose2::x)
      .def_readwrite("y", &Pose2::y)
      .def_readwrite("yaw", &Pose2::yaw)
      .def("to_local", [](const Pose2& p, F64Array pts) {
        // (N, 2) or (2,) world points -> target frame
        auto flat = pts.reshape({-1, 2});
        auto in = py::cast<F64Array>(flat);
        auto out = make_array<double>({in.shape(0), 2});
        auto a = in.unchecked<2>();
        auto o = out.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < in.shape(0); ++i) {
          const Vec2 l = p.to_local(Vec2(a(i, 0), a(i, 1)));
          o(i, 0) = l.x();
          o(i, 1) = l.y();
        }
        return pts.ndim() == 1 ? py::cast<py::array>(out.reshape({2})) : py::cast<py::array>(out);
      })
      .def("to_world", [](const Pose2& p, F64Array pts) {
        auto in = py::cast<F64Array>(pts.reshape({-1, 2}));
        auto out = make_array<double>({in.shape(0), 2});
        auto a = in.unchecked<2>();
        auto o = out.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < in.shape(0); ++i) {
          const Vec2 w = p.to_world(Vec2(a(i, 0), a(i, 1)));
          o(i, 0) = w.x();
          o(i, 1) = w.y();
        }
        return pts.ndim() == 1 ? py::cast<py::array>(out.reshape({2})) : py::cast<py::array>(out);
      })
      .def("__repr__", [](const Pose2& p) {
        return "Pose2(x=" + std::to_string(p.x) + ", y=" + std::to_string(p.y) +
               ", yaw=" + std::to_string(p.yaw) + ")";
      });

  py::class_<Lanelet>(m, "Lanelet")
      .def(py::init<>())
      .def_readwrite("id", &Lanelet::id)
      .def_property("centerline", [](const Lanelet& l) { return polyline_to_np(l.centerline); },
                    [](Lanelet& l, const F64Array& a) { l.centerline = np_to_polyline(a, "centerline"); })
      .def_property("left_bound", [](const Lanelet& l) { return polyline_to_np(l.left_bound); },
                    [](Lanelet& l, const F64Array& a) { l.left_bound = np_to_polyline(a, "left_bound"); })
      .def_property("right_bound", [](const Lanelet& l) { return polyline_to_np(l.right_bound); },
                    [](Lanelet& l, const F64Array& a) { l.right_bound = np_to_polyline(a, "right_bound"); })
      .def_readwrite("width", &Lanelet::width)
      .def_readwrite("predecessors", &Lanelet::predecessors)
      .def_readwrite("successors", &Lanelet::successors)
      .def_readwrite("left_neighbors", &Lanelet::left_neighbors)
      .def_readwrite("right_neighbors", &Lanelet::right_neighbors);

  py::enum_<AgentClass>(m, "AgentClass")
      .value("Unknown", AgentClass::Unknown)
      .value("Vehicle", AgentClass::Vehicle)
      .value("Pedestrian", AgentClass::Pedestrian)
      .value("Cyclist", AgentClass::Cyclist)
      .value("Motorcycle", AgentClass::Motorcycle)
      .value("Bus", AgentClass::Bus)
      .value("Truck", AgentClass::Truck);
  m.def("agent_class_name", [](AgentClass c) { return std::string(to_string(c)); });
  m.def("agent_class_from_string", &agent_class_from_string);
}

// Agents and their states.
void bind_agents(py::module_& m) {
  py::class_<AgentState>(m, "AgentState")
      .def(py::init<>())
      .def_readwrite("t", &AgentState::t)
      .def_readwrite("x", &AgentState::x)
      .def_readwrite("y", &AgentState::y)
      .def_readwrite("yaw", &AgentState::yaw)
      .def_readwrite("vx", &AgentState::vx)
      .def_readwrite("vy", &AgentState::vy)
      .def_readwrite("valid", &AgentState::valid);

  py::class_<Agent>(m, "Agent")
      .def(py::init<>())
      .def_static("from_arrays", &agent_from_arrays, py::arg("id"), py::arg("cls"),
                  py::arg("length"), py::arg("width"), py::arg("t"), py::arg("xy"),
                  py::arg("yaw"), py::arg("vxy"), py::arg("valid"),
                  "Builds an agent from track arrays (t ascending; cls as in scene.py).")
      .def("arrays", &agent_to_arrays, "History as numpy arrays: t, xy, yaw, vxy, valid.")
      .def_readwrite("id", &Agent::id)
      .def_readwrite("cls", &Agent::cls)
      .def_readwrite("length", &Agent::length)
      .def_readwrite("width", &Agent::width)
      .def_readwrite("history", &Agent::history);
  py::bind_vector<std::vector<Agent>>(m, "AgentList");
  py::implicitly_convertible<py::list, std::vector<Agent>>();
}

// The border checks of input_check.hpp, their limits, and the scene.
void bind_input_checks(py::module_& m) {
  py::enum_<InputFault>(m, "InputFault")
      .value("NonFinite", InputFault::NonFinite)
      .value("OutOfBounds", InputFault::OutOfBounds)
      .value("TimeOrder", InputFault::TimeOrder)
      .value("DuplicateId", InputFault::DuplicateId)
      .value("BadSize", InputFault::BadSize)
      .value("NoStateNow", InputFault::NoStateNow);
  m.def("input_fault_name", [](InputFault f) { return std::string(to_string(f)); });
  py::class_<Rejection>(m, "Rejection")
      .def_readonly("agent_id", &Rejection::agent_id)
      .def_readonly("cause", &Rejection::cause)
      .def_readonly("detail", &Rejection::detail)
      .def_property_readonly("cause_name", [](const Rejection& r) { return std::string(to_string(r.cause)); })
      .def("__str__", [](const Rejection& r) { return to_string(r); })
      .def("__repr__", [](const Rejection& r) { return "<Rejection " + to_string(r) + ">"; });
  m.attr("INPUT_LIMITS") = py::dict(
      py::arg("max_abs_coordinate") = InputLimits::max_abs_coordinate,
      py::arg("max_speed") = InputLimits::max_speed, py::arg("max_abs_yaw") = InputLimits::max_abs_yaw,
      py::arg("max_abs_time") = InputLimits::max_abs_time, py::arg("max_length") = InputLimits::max_length,
      py::arg("max_width") = InputLimits::max_width);
  m.def("check_agent", [](const Agent& a) -> py::object {
    InputFault cause;
    std::string detail;
    if (check_agent(a, cause, detail)) return py::none();
    return py::cast(Rejection{a.id, cause, detail});
  }, "None when the agent passes the core's input checks, else its Rejection.");
  m.def("check_agents", [](const std::vector<Agent>& agents) {
    std::vector<Rejection> out;
    std::vector<int64_t> scratch;
    check_agents(agents, out, scratch);
    return out;
  }, "One Rejection per agent that fails the input checks (repeated ids included), in agent order.");

  py::class_<Scene>(m, "Scene")
      .def(py::init<>())
      .def_readwrite("lanelets", &Scene::lanelets)
      .def_readwrite("agents", &Scene::agents)
      .def_readwrite("current_time", &Scene::current_time);
}

}  // namespace

void bind_scene(py::module_& m) {
  bind_config(m);
  bind_map_elements(m);
  bind_agents(m);
  bind_input_checks(m);
}

}  // namespace gohome::python
