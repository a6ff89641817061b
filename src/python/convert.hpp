#pragma once
// Conversions between the core's types and numpy / Python objects, shared by the bind_*.cpp
// files of the _core module. Arrays cross the boundary as copies.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gohome/config.hpp"
#include "gohome/ensemble.hpp"
#include "gohome/errors.hpp"
#include "gohome/fallback.hpp"
#include "gohome/featurizer.hpp"
#include "gohome/heatmap.hpp"
#include "gohome/input_check.hpp"
#include "gohome/lane_graph.hpp"
#include "gohome/model.hpp"
#include "gohome/predictor.hpp"
#include "gohome/sampler.hpp"
#include "gohome/scene.hpp"
#include "gohome/weights.hpp"

// Agents are passed by reference to featurize() once per sample: an opaque list avoids a copy of
// every track per call. Declared in every file of the module, before any use.
PYBIND11_MAKE_OPAQUE(std::vector<gohome::Agent>);

namespace gohome::python {

namespace py = pybind11;

using F32Array = py::array_t<float, py::array::c_style | py::array::forcecast>;
using F64Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using I64Array = py::array_t<int64_t, py::array::c_style | py::array::forcecast>;

template <typename T>
py::array_t<T> make_array(std::vector<py::ssize_t> shape) {
  return py::array_t<T>(shape);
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

template <typename T>
py::array_t<T> vec_to_np(const std::vector<T>& v) {
  auto a = make_array<T>({static_cast<py::ssize_t>(v.size())});
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), sizeof(T) * v.size());
  return a;
}

// (N, 2) float64 from a polyline.
py::array_t<double> polyline_to_np(const Polyline& p);

Polyline np_to_polyline(const F64Array& a, const char* what);

// The first `rows` rows of a row-major float matrix, reshaped to (rows, d1, d2) when d2 > 0.
py::array_t<float> rows_to_np(const RowMatrixXf& x, int rows, int d1 = 0, int d2 = 0);

py::list relations_to_np(const std::array<std::vector<std::pair<int, int>>, kNumRelations>& rel);

Agent agent_from_arrays(int64_t id, const std::string& cls, double length, double width,
                        const F64Array& t, const F64Array& xy, const F64Array& yaw,
                        const F64Array& vxy, const py::array_t<bool>& valid);

py::dict agent_to_arrays(const Agent& a);

std::map<std::string, Tensor> tensors_from_dict(const py::dict& d);

py::dict tensors_to_dict(const std::map<std::string, Tensor>& tensors);

Heatmap heatmap_from_dense(const HeatmapGeometry& g, const F32Array& values);
// Support = the given ascending pixel indices (a forward's sparse output), values beside them.
Heatmap heatmap_from_support(const HeatmapGeometry& g, const I64Array& index, const F32Array& values);

py::list end_points_to_list(const std::vector<EndPoint>& ends);

// The module's parts, in registration order (bindings.cpp).
void bind_scene(py::module_& m);
void bind_map(py::module_& m);
void bind_model(py::module_& m);
void bind_predictor(py::module_& m);
void bind_sim(py::module_& m);

}  // namespace gohome::python
