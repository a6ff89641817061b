// The lane graph and the featurizer: a scene as model inputs.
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

// Centerlines from bounds, lane pieces and the lane graph.
void bind_lane_graph(py::module_& m) {
  m.attr("MAX_LANELET_LENGTH") = kMaxLaneletLength;
  m.def("centerline_from_bounds", [](const F64Array& left, const F64Array& right) {
        const BoundsCenterline c = centerline_from_bounds(np_to_polyline(left, "left"), np_to_polyline(right, "right"));
        return py::make_tuple(polyline_to_np(c.centerline), c.width);
      }, py::arg("left"), py::arg("right"),
      "(centerline (N, 2), mean width) of a lanelet given by its bounds; LaneGraph.build's rule. "
      "Empty when a bound has fewer than 2 distinct points or a non-finite coordinate.");
  py::class_<LanePiece>(m, "LanePiece")
      .def_readonly("lanelet_id", &LanePiece::lanelet_id)
      .def_readonly("piece_index", &LanePiece::piece_index)
      .def_readonly("num_pieces", &LanePiece::num_pieces)
      .def_readonly("sub_lane", &LanePiece::sub_lane)
      .def_readonly("num_sub_lanes", &LanePiece::num_sub_lanes)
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
}

// A window's model inputs and the raster cells of its lanes.
void bind_features(py::module_& m) {
  py::class_<Features>(m, "Features")
      .def(py::init<>())
      .def_readonly("frame", &Features::frame)
      .def_readonly("num_lanes", &Features::num_lanes)
      .def_readonly("num_agents", &Features::num_agents)
      .def_property_readonly("lane_points", [](const Features& f) {
        const int p = static_cast<int>(f.lane_points.cols()) / kLanePointDim;
        return rows_to_np(f.lane_points, f.num_lanes, p, kLanePointDim);
      }, "(num_lanes, lane_points, 5)")
      .def_property_readonly("lane_local", [](const Features& f) {
        const int p = static_cast<int>(f.lane_local.cols()) / kLanePointDim;
        return rows_to_np(f.lane_local, f.lane_local_valid ? f.num_lanes : 0, p, kLanePointDim);
      }, "(num_lanes, lane_points, 5), lane_frame \"lane\" only (else no rows)")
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
}

// The featurizer: a scene as model inputs.
void bind_featurizer(py::module_& m) {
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
      .def("piece_local_points", [](const Featurizer& fz, const LaneGraph& g, const std::vector<int>& pieces) {
             const int P = fz.config().lane_points;
             py::array_t<float> out({static_cast<py::ssize_t>(pieces.size()), static_cast<py::ssize_t>(P),
                                     static_cast<py::ssize_t>(kLanePointDim)});
             float* data = out.mutable_data();
             for (size_t i = 0; i < pieces.size(); ++i)
               fz.piece_local_points(g, pieces[i], data + i * P * kLanePointDim);
             return out;
           }, py::arg("graph"), py::arg("pieces"),
           "lane_points rows of the given pieces, each in its own frame: (n, lane_points, 5) float32")
      .def("keep_recent_target_states", [](const Featurizer& fz, py::array agent_feats, py::array target_hist,
                                           const std::vector<int>& keep) {
             // In place, on a batch: agent_feats (B, A, hist_steps, 6) or (B, A, hist_steps*6),
             // target_hist (B, hist_steps*3) or (B, hist_steps, 3); float32, C-contiguous and
             // writable (numpy views of CPU tensors qualify).
             const py::ssize_t Th = fz.config().hist_steps;
             const py::ssize_t row = Th * kAgentStepDim, hist = Th * kTargetStepDim;
             auto check = [](const py::array& a, const char* name) {
               if (!py::isinstance<py::array_t<float>>(a) || !(a.flags() & py::array::c_style) || !a.writeable() ||
                   a.ndim() < 2)
                 throw InputError(std::string("keep_recent_target_states: ") + name +
                                  " must be a writable C-contiguous float32 array with a batch axis");
             };
             check(agent_feats, "agent_feats");
             check(target_hist, "target_hist");
             const py::ssize_t b = agent_feats.shape(0);
             if (target_hist.shape(0) != b || static_cast<py::ssize_t>(keep.size()) != b)
               throw InputError("keep_recent_target_states: agent_feats, target_hist and keep disagree on the batch");
             const py::ssize_t per_item = b ? agent_feats.size() / b : 0;
             const py::ssize_t last = agent_feats.shape(agent_feats.ndim() - 1);
             if (b && (per_item < row || per_item % row || (last != kAgentStepDim && last != row)))
               throw InputError("keep_recent_target_states: agent_feats is not (B, agents, " + std::to_string(Th) +
                                " steps x " + std::to_string(kAgentStepDim) + ")");
             if (b && target_hist.size() / b != hist)
               throw InputError("keep_recent_target_states: target_hist is not (B, " + std::to_string(Th) +
                                " steps x " + std::to_string(kTargetStepDim) + ")");
             float* af = static_cast<float*>(agent_feats.mutable_data());
             float* th = static_cast<float*>(target_hist.mutable_data());
             for (py::ssize_t i = 0; i < b; ++i)
               fz.keep_recent_target_states(keep[i], af + i * per_item, th + i * hist);
           }, py::arg("agent_feats"), py::arg("target_hist"), py::arg("keep"),
           "Training augmentation, in place: item i as if the target's track had begun keep[i] - 1 "
           "steps before t_now (row 0 of agent_feats is the target).")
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
}

}  // namespace

void bind_map(py::module_& m) {
  bind_lane_graph(m);
  bind_features(m);
  bind_featurizer(m);
}

}  // namespace gohome::python
