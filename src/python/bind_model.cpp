// Heatmaps, the sampler, weights files and the network, step by step.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "convert.hpp"
#include "gohome/kernels/gemm.hpp"

namespace gohome::python {

using namespace gohome;

namespace {

// Heatmap grids and heatmaps.
void bind_heatmap(py::module_& m) {
  py::class_<HeatmapGeometry>(m, "HeatmapGeometry")
      .def(py::init<>())
      .def(py::init([](int rows, int cols, double resolution, double origin_x, double origin_y) {
             return HeatmapGeometry{rows, cols, resolution, origin_x, origin_y};
           }), py::arg("rows"), py::arg("cols"), py::arg("resolution"), py::arg("origin_x"),
           py::arg("origin_y"))
      .def_static("from_config", &HeatmapGeometry::from_config)
      .def_property_readonly("pixels", [](const HeatmapGeometry& g) { return g.rows * g.cols; })
      .def("centers", [](const HeatmapGeometry& g) {
        // (rows*cols, 2) float64 pixel centres, in flat index order.
        const int n = g.rows * g.cols;
        auto a = make_array<double>({n, 2});
        auto v = a.mutable_unchecked<2>();
        for (int i = 0; i < n; ++i) {
          const Vec2 c = g.center(i);
          v(i, 0) = c.x();
          v(i, 1) = c.y();
        }
        return a;
      })
      .def("__eq__", &HeatmapGeometry::operator==)
      .def("__repr__", [](const HeatmapGeometry& g) {
        return "HeatmapGeometry(rows=" + std::to_string(g.rows) + ", cols=" + std::to_string(g.cols) +
               ", resolution=" + std::to_string(g.resolution) + ", origin_x=" + std::to_string(g.origin_x) +
               ", origin_y=" + std::to_string(g.origin_y) + ")";
      })
      .def(py::pickle(
          [](const HeatmapGeometry& g) { return py::make_tuple(g.rows, g.cols, g.resolution, g.origin_x, g.origin_y); },
          [](const py::tuple& t) {
            return HeatmapGeometry{t[0].cast<int>(), t[1].cast<int>(), t[2].cast<double>(),
                                   t[3].cast<double>(), t[4].cast<double>()};
          }))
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
      .def_static("from_support", &heatmap_from_support, py::arg("geometry"), py::arg("index"),
                  py::arg("values"), "Support = the given ascending pixel indices, with their values.")
      .def_readonly("geometry", &Heatmap::geometry)
      .def_property_readonly("values", [](const Heatmap& h) { return vec_to_np(h.values); })
      .def_property_readonly("support", [](const Heatmap& h) {
        std::vector<int64_t> v(h.support.begin(), h.support.end());
        return vec_to_np(v);
      });
}

// End points, the greedy sampler, ensembling and the active product kernel.
void bind_sampler(py::module_& m) {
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

  m.def("core_build_level", [] { return std::string(kernels::build_level()); },
        "The instruction-set level of the core build this process loaded (x86-64-v4, x86-64-v3, "
        "x86-64: glibc-hwcaps picks the best one the CPU runs).");
  m.def("product_kernel", [] { return std::string(kernels::isa_name(kernels::active_isa())); },
        "The packed-product kernel this process runs (generic, avx2 or avx512; GOHOME_KERNEL forces one).");
}

// Weights files, workspaces and the network's steps.
void bind_network(py::module_& m) {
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
      .def("rank", [](const Model& model, const Features& f, Workspace& ws, py::object pieces) {
             if (pieces.is_none()) {
               model.rank(f, ws);
             } else {
               const F32Array a = pieces.cast<F32Array>();
               if (a.ndim() != 2) throw InputError("rank: piece_encodings must be (pieces, channels)");
               RowMatrixXf enc(a.shape(0), a.shape(1));
               std::memcpy(enc.data(), a.data(), sizeof(float) * static_cast<size_t>(a.size()));
               model.rank(f, ws, &enc);
             }
           }, py::arg("features"), py::arg("workspace"), py::arg("piece_encodings") = py::none(),
           "Steps 1-9 (encoders, graph, lane scores, top-k) into the workspace; piece_encodings: "
           "encode_pieces() of the map (lane_frame \"lane\"), else lane_local is encoded.")
      .def("encode_pieces", [](const Model& model, const LaneGraph& g) {
             RowMatrixXf out;
             model.encode_pieces(g, out);
             return rows_to_np(out, static_cast<int>(out.rows()));
           }, py::arg("graph"), "lane_frame \"lane\": the lane encoder on every piece of the map, (pieces, C)")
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
}

}  // namespace

void bind_model(py::module_& m) {
  bind_heatmap(m);
  bind_sampler(m);
  bind_network(m);
}

}  // namespace gohome::python
