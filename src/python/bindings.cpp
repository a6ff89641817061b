// pybind11 module gohome_training._core: the C++ core as training, export and evaluation see it.
// Arrays cross the boundary as numpy copies; the single scene-record conversion lives in
// training/gohome_training/core.py.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "gohome/config.hpp"
#include "gohome/errors.hpp"
#include "gohome/fallback.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/heatmap.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/model.hpp"
#include "gohome/predictor.hpp"
#include "gohome/sampler.hpp"
#include "gohome/scene.hpp"
#include "gohome/sim/synthetic.hpp"
#include "gohome/weights.hpp"

namespace py = pybind11;
using namespace gohome;

// Agents are passed by reference to featurize() once per sample: an opaque list avoids a copy of
// every track per call.
PYBIND11_MAKE_OPAQUE(std::vector<gohome::Agent>);

namespace {

using F32Array = py::array_t<float, py::array::c_style | py::array::forcecast>;
using F64Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

template <typename T>
py::array_t<T> make_array(std::vector<py::ssize_t> shape) {
  return py::array_t<T>(shape);
}

// (N, 2) float64 from a polyline.
py::array_t<double> polyline_to_np(const Polyline& p) {
  auto a = make_array<double>({static_cast<py::ssize_t>(p.size()), 2});
  auto m = a.mutable_unchecked<2>();
  for (size_t i = 0; i < p.size(); ++i) {
    m(i, 0) = p[i].x();
    m(i, 1) = p[i].y();
  }
  return a;
}

Polyline np_to_polyline(const F64Array& a, const char* what) {
  if (a.size() == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw InputError(std::string(what) + ": expected an (N, 2) array");
  auto m = a.unchecked<2>();
  Polyline p(static_cast<size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) p[i] = Vec2(m(i, 0), m(i, 1));
  return p;
}

template <typename Derived>
py::array_t<double> matrix_to_np(const Eigen::MatrixBase<Derived>& x) {
  auto a = make_array<double>({static_cast<py::ssize_t>(x.rows()), static_cast<py::ssize_t>(x.cols())});
  auto m = a.template mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index j = 0; j < x.cols(); ++j) m(i, j) = static_cast<double>(x(i, j));
  return a;
}

template <typename Derived>
py::array_t<double> vector_to_np(const Eigen::MatrixBase<Derived>& x) {
  auto a = make_array<double>({static_cast<py::ssize_t>(x.size())});
  auto m = a.template mutable_unchecked<1>();
  for (Eigen::Index i = 0; i < x.size(); ++i) m(i) = static_cast<double>(x(i));
  return a;
}

// The first `rows` rows of a row-major float matrix, reshaped to (rows, d1, d2) when d2 > 0.
py::array_t<float> rows_to_np(const RowMatrixXf& x, int rows, int d1 = 0, int d2 = 0) {
  rows = std::max(0, std::min<int>(rows, static_cast<int>(x.rows())));
  std::vector<py::ssize_t> shape = {rows, static_cast<py::ssize_t>(x.cols())};
  if (d2 > 0) shape = {rows, d1, d2};
  auto a = make_array<float>(shape);
  if (rows > 0) std::memcpy(a.mutable_data(), x.data(), sizeof(float) * rows * x.cols());
  return a;
}

template <typename T>
py::array_t<T> vec_to_np(const std::vector<T>& v) {
  auto a = make_array<T>({static_cast<py::ssize_t>(v.size())});
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), sizeof(T) * v.size());
  return a;
}

py::list relations_to_np(const std::array<std::vector<std::pair<int, int>>, kNumRelations>& rel) {
  py::list out;
  for (const auto& r : rel) {
    auto a = make_array<int64_t>({static_cast<py::ssize_t>(r.size()), 2});
    auto m = a.mutable_unchecked<2>();
    for (size_t i = 0; i < r.size(); ++i) {
      m(i, 0) = r[i].first;
      m(i, 1) = r[i].second;
    }
    out.append(a);
  }
  return out;
}

Agent agent_from_arrays(int64_t id, const std::string& cls, double length, double width,
                        const F64Array& t, const F64Array& xy, const F64Array& yaw,
                        const F64Array& vxy, const py::array_t<bool>& valid) {
  const py::ssize_t n = t.size();
  auto bad = [&](const char* what) {
    return InputError("agent " + std::to_string(id) + ": " + what + " does not match t (" +
                      std::to_string(n) + " samples)");
  };
  if (xy.ndim() != 2 || xy.shape(0) != n || xy.shape(1) != 2) throw bad("xy (N, 2)");
  if (yaw.size() != n) throw bad("yaw (N)");
  if (vxy.ndim() != 2 || vxy.shape(0) != n || vxy.shape(1) != 2) throw bad("vxy (N, 2)");
  if (valid.size() != n) throw bad("valid (N)");
  Agent a;
  a.id = id;
  a.cls = agent_class_from_string(cls);
  a.length = length;
  a.width = width;
  a.history.resize(static_cast<size_t>(n));
  auto tt = t.unchecked<1>();
  auto p = xy.unchecked<2>();
  auto y = yaw.unchecked<1>();
  auto v = vxy.unchecked<2>();
  auto ok = valid.unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    AgentState& s = a.history[i];
    s.t = tt(i);
    s.x = p(i, 0);
    s.y = p(i, 1);
    s.yaw = y(i);
    s.vx = v(i, 0);
    s.vy = v(i, 1);
    s.valid = ok(i);
    if (i > 0 && !(s.t >= a.history[i - 1].t))
      throw InputError("agent " + std::to_string(id) + ": t is not ascending at sample " +
                       std::to_string(i));
  }
  return a;
}

py::dict agent_to_arrays(const Agent& a) {
  const py::ssize_t n = static_cast<py::ssize_t>(a.history.size());
  auto t = make_array<double>({n});
  auto xy = make_array<double>({n, 2});
  auto yaw = make_array<double>({n});
  auto vxy = make_array<double>({n, 2});
  auto valid = make_array<bool>({n});
  auto mt = t.mutable_unchecked<1>();
  auto mxy = xy.mutable_unchecked<2>();
  auto myaw = yaw.mutable_unchecked<1>();
  auto mv = vxy.mutable_unchecked<2>();
  auto mval = valid.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const AgentState& s = a.history[i];
    mt(i) = s.t;
    mxy(i, 0) = s.x;
    mxy(i, 1) = s.y;
    myaw(i) = s.yaw;
    mv(i, 0) = s.vx;
    mv(i, 1) = s.vy;
    mval(i) = s.valid;
  }
  py::dict d;
  d["t"] = t;
  d["xy"] = xy;
  d["yaw"] = yaw;
  d["vxy"] = vxy;
  d["valid"] = valid;
  return d;
}

std::map<std::string, Tensor> tensors_from_dict(const py::dict& d) {
  std::map<std::string, Tensor> out;
  for (auto item : d) {
    const std::string name = py::cast<std::string>(item.first);
    F32Array a = py::cast<F32Array>(item.second);
    Tensor t;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) t.shape.push_back(a.shape(i));
    t.data.assign(a.data(), a.data() + a.size());
    out.emplace(name, std::move(t));
  }
  return out;
}

py::dict tensors_to_dict(const std::map<std::string, Tensor>& tensors) {
  py::dict d;
  for (const auto& [name, t] : tensors) {
    std::vector<py::ssize_t> shape(t.shape.begin(), t.shape.end());
    py::array_t<float> a(shape);
    if (!t.data.empty()) std::memcpy(a.mutable_data(), t.data.data(), sizeof(float) * t.data.size());
    d[py::str(name)] = a;
  }
  return d;
}

Heatmap heatmap_from_dense(const HeatmapGeometry& g, const F32Array& values) {
  if (values.size() != static_cast<py::ssize_t>(g.rows) * g.cols)
    throw InputError("heatmap: " + std::to_string(values.size()) + " values for " +
                     std::to_string(g.rows) + "x" + std::to_string(g.cols) + " pixels");
  Heatmap h;
  h.reset(g);
  const float* v = values.data();
  for (py::ssize_t i = 0; i < values.size(); ++i) {
    h.values[i] = v[i];
    if (v[i] != 0.f) h.support.push_back(static_cast<int>(i));
  }
  return h;
}

py::list end_points_to_list(const std::vector<EndPoint>& ends) {
  py::list out;
  for (const auto& e : ends) out.append(e);
  return out;
}

}  // namespace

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

  // ---- config ----------------------------------------------------------------------------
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
      .def_readwrite("num_heads", &ModelConfig::num_heads)
      .def_readwrite("hist_steps", &ModelConfig::hist_steps)
      .def_readwrite("future_steps", &ModelConfig::future_steps)
      .def_readwrite("dt", &ModelConfig::dt)
      .def_readwrite("input_range", &ModelConfig::input_range)
      .def_readwrite("max_lanes", &ModelConfig::max_lanes)
      .def_readwrite("max_agents", &ModelConfig::max_agents)
      .def_readwrite("lane_points", &ModelConfig::lane_points)
      .def_readwrite("lane_split_length", &ModelConfig::lane_split_length)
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

  // ---- scene -----------------------------------------------------------------------------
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

  py::class_<Scene>(m, "Scene")
      .def(py::init<>())
      .def_readwrite("lanelets", &Scene::lanelets)
      .def_readwrite("agents", &Scene::agents)
      .def_readwrite("current_time", &Scene::current_time);

  // ---- lane graph ------------------------------------------------------------------------
  py::class_<LanePiece>(m, "LanePiece")
      .def_readonly("lanelet_id", &LanePiece::lanelet_id)
      .def_readonly("piece_index", &LanePiece::piece_index)
      .def_readonly("num_pieces", &LanePiece::num_pieces)
      .def_readonly("length", &LanePiece::length)
      .def_property_readonly("points", [](const LanePiece& p) { return matrix_to_np(p.points); })
      .def_property_readonly("tangents", [](const LanePiece& p) { return matrix_to_np(p.tangents); })
      .def_property_readonly("widths", [](const LanePiece& p) { return vector_to_np(p.widths); })
      .def_property_readonly("polygon", [](const LanePiece& p) { return polyline_to_np(p.polygon); })
      .def_property_readonly("relations", [](const LanePiece& p) {
        py::list out;
        for (const auto& r : p.relations) out.append(py::cast(r));
        return out;
      })
      .def_property_readonly("cell_xy", [](const LanePiece& p) { return matrix_to_np(p.cell_xy); })
      .def_property_readonly("cell_heading", [](const LanePiece& p) { return vector_to_np(p.cell_heading); })
      .def_property_readonly("cell_curvature", [](const LanePiece& p) { return vector_to_np(p.cell_curvature); })
      .def_property_readonly("cell_occupancy", [](const LanePiece& p) { return vector_to_np(p.cell_occupancy); });

  py::class_<LaneGraph>(m, "LaneGraph")
      .def(py::init<>())
      .def_static("build", &LaneGraph::build, py::arg("lanelets"), py::arg("config"))
      .def_property_readonly("num_pieces", [](const LaneGraph& g) { return g.pieces().size(); })
      .def("__len__", [](const LaneGraph& g) { return g.pieces().size(); })
      .def("piece", [](const LaneGraph& g, int i) -> const LanePiece& {
             if (i < 0 || i >= static_cast<int>(g.pieces().size()))
               throw py::index_error("piece " + std::to_string(i) + " out of range");
             return g.pieces()[i];
           }, py::return_value_policy::reference_internal)
      .def_property_readonly("warnings", &LaneGraph::warnings)
      .def("empty", &LaneGraph::empty)
      .def("pieces_containing", [](const LaneGraph& g, double x, double y) {
             return g.pieces_containing(Vec2(x, y));
           }, py::arg("x"), py::arg("y"), "Pieces whose polygon contains the world point, ascending.")
      .def("distance_to_nearest_lane", [](const LaneGraph& g, double x, double y) {
        return g.distance_to_nearest_lane(Vec2(x, y));
      });

  // ---- features --------------------------------------------------------------------------
  py::class_<Features>(m, "Features")
      .def(py::init<>())
      .def_readonly("frame", &Features::frame)
      .def_readonly("num_lanes", &Features::num_lanes)
      .def_readonly("num_agents", &Features::num_agents)
      .def_property_readonly("lane_points", [](const Features& f) {
        const int p = static_cast<int>(f.lane_points.cols()) / kLanePointDim;
        return rows_to_np(f.lane_points, f.num_lanes, p, kLanePointDim);
      }, "(num_lanes, lane_points, 5)")
      .def_property_readonly("lane_piece", [](const Features& f) {
        std::vector<int64_t> v(f.lane_piece.begin(), f.lane_piece.begin() + f.num_lanes);
        return vec_to_np(v);
      })
      .def_property_readonly("relations", [](const Features& f) { return relations_to_np(f.relations); },
                             "[pred, succ, left, right] each (E, 2) int64 (dst, src)")
      .def_property_readonly("agent_feats", [](const Features& f) {
        const int th = static_cast<int>(f.agent_feats.cols()) / kAgentStepDim;
        return rows_to_np(f.agent_feats, f.num_agents, th, kAgentStepDim);
      }, "(num_agents, hist_steps, 6)")
      .def_property_readonly("agent_ids", [](const Features& f) {
        std::vector<int64_t> v(f.agent_ids.begin(), f.agent_ids.begin() + f.num_agents);
        return vec_to_np(v);
      })
      .def_property_readonly("target_hist", [](const Features& f) {
        std::vector<float> v(f.target_hist.data(), f.target_hist.data() + f.target_hist.size());
        return vec_to_np(v);
      });

  py::class_<RasterCells>(m, "RasterCells")
      .def_readonly("num_lanes", &RasterCells::num_lanes)
      .def_property_readonly("geom", [](const RasterCells& c) {
        const int rows = c.num_lanes > 0 ? static_cast<int>(c.pixel.size()) : 0;
        return rows_to_np(c.geom, std::min<int>(rows, static_cast<int>(c.geom.rows())));
      }, "(num_lanes*raster_cells, 6)")
      .def_property_readonly("pixel", [](const RasterCells& c) { return vec_to_np(c.pixel); });

  py::class_<Featurizer>(m, "Featurizer")
      .def(py::init<const ModelConfig&>())
      .def_property_readonly("config", &Featurizer::config)
      .def("featurize", [](const Featurizer& fz, const LaneGraph& g, const std::vector<Agent>& agents,
                           size_t target_index, double t_now) {
             Features f;
             fz.featurize(g, agents, target_index, t_now, f);
             return f;
           }, py::arg("graph"), py::arg("agents"), py::arg("target_index"), py::arg("t_now"))
      .def("raster_cells", [](const Featurizer& fz, const LaneGraph& g, const Features& f,
                              const std::vector<int>& lanes) {
             RasterCells c;
             fz.raster_cells(g, f, lanes.data(), static_cast<int>(lanes.size()), c);
             // Trim to the requested lanes so that Python sees exactly n*raster_cells rows.
             const size_t rows = lanes.size() * static_cast<size_t>(fz.config().raster_cells());
             c.pixel.resize(std::min(rows, c.pixel.size()));
             return c;
           }, py::arg("graph"), py::arg("features"), py::arg("lanes"))
      .def("raster_cells_for", [](const Featurizer& fz, const LaneGraph& g, const Pose2& frame,
                                  const std::vector<int>& pieces) {
             // Raster cells of the given pieces in the given target frame: what raster_cells()
             // gives for a Features whose lanes are these pieces (training caches only the pieces).
             for (size_t i = 0; i < pieces.size(); ++i)
               if (pieces[i] < 0 || pieces[i] >= static_cast<int>(g.pieces().size()))
                 throw InputError("raster_cells_for: piece " + std::to_string(pieces[i]) +
                                  " at position " + std::to_string(i) + " out of range (" +
                                  std::to_string(g.pieces().size()) + " pieces)");
             Features f;
             f.frame = frame;
             f.num_lanes = static_cast<int>(pieces.size());
             f.lane_piece = pieces;
             std::vector<int> lanes(pieces.size());
             for (size_t i = 0; i < lanes.size(); ++i) lanes[i] = static_cast<int>(i);
             RasterCells c;
             fz.raster_cells(g, f, lanes.data(), static_cast<int>(lanes.size()), c);
             const int cells = fz.config().raster_cells();
             const int rows = static_cast<int>(pieces.size()) * cells;
             auto geom = rows_to_np(c.geom, rows).reshape({static_cast<py::ssize_t>(pieces.size()),
                                                           static_cast<py::ssize_t>(cells),
                                                           static_cast<py::ssize_t>(kCellGeomDim)});
             std::vector<int32_t> pix(c.pixel.begin(), c.pixel.begin() + rows);
             auto pixel = vec_to_np(pix).reshape({static_cast<py::ssize_t>(pieces.size()),
                                                  static_cast<py::ssize_t>(cells)});
             return py::make_tuple(geom, pixel);
           }, py::arg("graph"), py::arg("frame"), py::arg("pieces"),
           "(geom (n, raster_cells, 6) float32, pixel (n, raster_cells) int32)")
      .def("pixel_index", &Featurizer::pixel_index)
      .def("pixel_center", [](const Featurizer& fz, int i) {
        const Vec2 c = fz.pixel_center(i);
        return py::make_tuple(c.x(), c.y());
      })
      .def("state_at", [](const Featurizer& fz, const Agent& a, double t) -> py::object {
        AgentState s;
        if (!fz.state_at(a, t, s)) return py::none();
        return py::cast(s);
      })
      .def("states_at", [](const Featurizer& fz, const Agent& a, const F64Array& times) {
        // (n, 6): x, y, yaw, vx, vy, valid (0/1) at each time.
        auto t = times.unchecked<1>();
        auto out = make_array<double>({times.size(), 6});
        auto o = out.mutable_unchecked<2>();
        for (py::ssize_t i = 0; i < times.size(); ++i) {
          AgentState s;
          const bool ok = fz.state_at(a, t(i), s);
          o(i, 0) = ok ? s.x : 0.0;
          o(i, 1) = ok ? s.y : 0.0;
          o(i, 2) = ok ? s.yaw : 0.0;
          o(i, 3) = ok ? s.vx : 0.0;
          o(i, 4) = ok ? s.vy : 0.0;
          o(i, 5) = ok ? 1.0 : 0.0;
        }
        return out;
      }, py::arg("agent"), py::arg("times"));

  // ---- heatmap, sampler ------------------------------------------------------------------
  py::class_<HeatmapGeometry>(m, "HeatmapGeometry")
      .def(py::init<>())
      .def_static("from_config", &HeatmapGeometry::from_config)
      .def_readwrite("rows", &HeatmapGeometry::rows)
      .def_readwrite("cols", &HeatmapGeometry::cols)
      .def_readwrite("resolution", &HeatmapGeometry::resolution)
      .def_readwrite("origin_x", &HeatmapGeometry::origin_x)
      .def_readwrite("origin_y", &HeatmapGeometry::origin_y)
      .def("index", &HeatmapGeometry::index)
      .def("center", [](const HeatmapGeometry& g, int i) {
        const Vec2 c = g.center(i);
        return py::make_tuple(c.x(), c.y());
      });

  py::class_<Heatmap>(m, "Heatmap")
      .def(py::init<>())
      .def_static("from_dense", &heatmap_from_dense, py::arg("geometry"), py::arg("values"),
                  "Support = the non-zero pixels.")
      .def_readonly("geometry", &Heatmap::geometry)
      .def_property_readonly("values", [](const Heatmap& h) { return vec_to_np(h.values); })
      .def_property_readonly("support", [](const Heatmap& h) {
        std::vector<int64_t> v(h.support.begin(), h.support.end());
        return vec_to_np(v);
      });

  py::class_<EndPoint>(m, "EndPoint")
      .def(py::init<>())
      .def(py::init([](double x, double y, double mass, double p) { return EndPoint{x, y, mass, p}; }),
           py::arg("x"), py::arg("y"), py::arg("mass") = 0.0, py::arg("probability") = 0.0)
      .def_readwrite("x", &EndPoint::x)
      .def_readwrite("y", &EndPoint::y)
      .def_readwrite("mass", &EndPoint::mass)
      .def_readwrite("probability", &EndPoint::probability);

  py::class_<GreedySampler>(m, "GreedySampler")
      .def(py::init<double, int>(), py::arg("radius"), py::arg("mean_shift_steps") = 0)
      .def_property_readonly("radius", &GreedySampler::radius)
      .def_property_readonly("mean_shift_steps", &GreedySampler::mean_shift_steps)
      .def("sample", [](GreedySampler& s, const Heatmap& h, int k) {
        std::vector<EndPoint> out;
        s.sample(h, k, out);
        return end_points_to_list(out);
      });

  m.def("ensemble_heatmaps", [](const std::vector<const Heatmap*>& maps, const std::vector<double>& w) {
    Heatmap out;
    ensemble_heatmaps(maps, w, out);
    return out;
  });

  // ---- weights, model --------------------------------------------------------------------
  m.def("expected_tensors", [](const ModelConfig& cfg) {
    py::list out;
    for (const auto& s : expected_tensors(cfg)) out.append(py::make_tuple(s.name, s.shape));
    return out;
  }, "[(name, shape)] of every tensor the network needs");

  py::class_<WeightsFile>(m, "WeightsFile")
      .def_static("load", &WeightsFile::load)
      .def_static("save", [](const std::string& path, const ModelConfig& cfg, const py::dict& t) {
        WeightsFile::save(path, cfg, tensors_from_dict(t));
      }, py::arg("path"), py::arg("config"), py::arg("tensors"))
      .def_property_readonly("config", &WeightsFile::config)
      .def("tensors", [](const WeightsFile& w) { return tensors_to_dict(w.tensors()); });

  py::class_<Workspace>(m, "Workspace")
      .def(py::init<>())
      .def_property_readonly("top_lanes", [](const Workspace& ws) {
        std::vector<int> top(ws.top_lanes.begin(), ws.top_lanes.end());
        return top;
      })
      .def_readonly("heatmap", &Workspace::heatmap);

  py::class_<Model>(m, "Model")
      .def(py::init<const WeightsFile&>())
      .def_static("load", [](const std::string& path) { return Model(WeightsFile::load(path)); })
      .def_static("random_tensors", [](const ModelConfig& cfg, unsigned seed) {
        return tensors_to_dict(Model::random_tensors(cfg, seed));
      })
      .def_property_readonly("config", &Model::config)
      .def("rank", &Model::rank, py::arg("features"), py::arg("workspace"),
           "Steps 1-9 (encoders, graph, lane scores, top-k) into the workspace.")
      .def("heatmap", &Model::heatmap, py::arg("cells"), py::arg("workspace"),
           "Steps 10-13 on the raster cells of workspace.top_lanes (Featurizer.raster_cells).")
      .def("activations", [](const Model& model, const Features& f, const Workspace& ws) {
        // The workspace's activations after rank() and heatmap() on f, as numpy arrays.
        const int L = f.num_lanes, N = f.num_agents;
        const int k = static_cast<int>(ws.top_lanes.size());
        const int cells = k * model.config().raster_cells();
        py::dict d;
        d["lane_enc"] = rows_to_np(ws.lane_enc, L);
        d["graph1"] = rows_to_np(ws.graph1, L);
        d["agent_enc"] = rows_to_np(ws.agent_enc, N);
        d["agents"] = rows_to_np(ws.agents, N);
        d["graph2"] = rows_to_np(ws.graph2, L);
        std::vector<float> scores(ws.lane_scores.data(), ws.lane_scores.data() + std::min<Eigen::Index>(L, ws.lane_scores.size()));
        d["lane_scores"] = vec_to_np(scores);
        std::vector<int64_t> top(ws.top_lanes.begin(), ws.top_lanes.end());
        d["top_lanes"] = vec_to_np(top);
        d["cell_feats"] = rows_to_np(ws.cell_feats, cells);
        d["cell_prob"] = rows_to_np(ws.cell_prob, cells);
        d["heatmap"] = vec_to_np(ws.heatmap.values);
        std::vector<int64_t> support(ws.heatmap.support.begin(), ws.heatmap.support.end());
        d["heatmap_support"] = vec_to_np(support);
        return d;
      }, py::arg("features"), py::arg("workspace"))
      .def("complete", [](const Model& model, const Features& f, const std::vector<EndPoint>& ends) {
        std::vector<Eigen::MatrixX2d> out;
        model.complete(f, ends, static_cast<int>(ends.size()), out);
        py::list l;
        for (size_t i = 0; i < ends.size() && i < out.size(); ++i) l.append(matrix_to_np(out[i]));
        return l;
      }, py::arg("features"), py::arg("ends"), "(future_steps, 2) target-frame points per end point");

  // ---- predictor -------------------------------------------------------------------------
  py::class_<PredictOptions>(m, "PredictOptions")
      .def(py::init<>())
      .def_readwrite("return_heatmap", &PredictOptions::return_heatmap)
      .def_readwrite("max_lane_distance", &PredictOptions::max_lane_distance)
      .def_readwrite("parked_speed", &PredictOptions::parked_speed)
      .def("validate", &PredictOptions::validate);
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
      .def("predict", [](Predictor& p, const std::vector<Agent>& agents, double t_now,
                         const std::vector<int64_t>& ids, const PredictOptions& o) {
             return p.predict(agents, t_now, ids, o);
           }, py::arg("agents"), py::arg("t_now"), py::arg("target_ids"),
           py::arg("options") = PredictOptions{});

  m.def("physics_fallback", [](const AgentState& s, int k, int steps, double dt) {
    py::list out;
    for (const auto& mode : physics_fallback(s, k, steps, dt))
      out.append(py::make_tuple(matrix_to_np(mode.points), mode.probability));
    return out;
  });

  // ---- synthetic scenes ------------------------------------------------------------------
  py::module_ syn = m.def_submodule("synthetic", "Procedural scenes (gohome::synthetic)");
  py::enum_<synthetic::Layout>(syn, "Layout")
      .value("StraightRoad", synthetic::Layout::StraightRoad)
      .value("Curve", synthetic::Layout::Curve)
      .value("Intersection4", synthetic::Layout::Intersection4)
      .value("IntersectionT", synthetic::Layout::IntersectionT)
      .value("Merge", synthetic::Layout::Merge)
      .value("Roundabout", synthetic::Layout::Roundabout);
  syn.def("layout_name", [](synthetic::Layout l) { return std::string(synthetic::to_string(l)); });
  syn.def("layout_from_string", &synthetic::layout_from_string);
  py::class_<synthetic::Options>(syn, "Options")
      .def(py::init<>())
      .def_readwrite("layout", &synthetic::Options::layout)
      .def_readwrite("seed", &synthetic::Options::seed)
      .def_readwrite("num_agents", &synthetic::Options::num_agents)
      .def_readwrite("duration", &synthetic::Options::duration)
      .def_readwrite("dt", &synthetic::Options::dt)
      .def_readwrite("position_noise", &synthetic::Options::position_noise)
      .def_readwrite("num_pedestrians", &synthetic::Options::num_pedestrians)
      .def_readwrite("current_time", &synthetic::Options::current_time);
  syn.def("generate", &synthetic::generate);
  syn.def("generate_grid", py::overload_cast<int, int, int, uint64_t>(&synthetic::generate_grid),
          py::arg("blocks_x"), py::arg("blocks_y"), py::arg("num_agents"), py::arg("seed"));
  syn.def("generate_grid", py::overload_cast<int, int, const synthetic::Options&>(&synthetic::generate_grid),
          py::arg("blocks_x"), py::arg("blocks_y"), py::arg("options"));
  syn.def("write_lanelet2_osm", &synthetic::write_lanelet2_osm);
  syn.def("write_interaction_csv", &synthetic::write_interaction_csv);
}
