#include "convert.hpp"

#include <algorithm>

namespace gohome::python {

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

// The first `rows` rows of a row-major float matrix, reshaped to (rows, d1, d2) when d2 > 0.
py::array_t<float> rows_to_np(const RowMatrixXf& x, int rows, int d1, int d2) {
  rows = std::max(0, std::min<int>(rows, static_cast<int>(x.rows())));
  std::vector<py::ssize_t> shape = {rows, static_cast<py::ssize_t>(x.cols())};
  if (d2 > 0) shape = {rows, d1, d2};
  auto a = make_array<float>(shape);
  if (rows > 0) std::memcpy(a.mutable_data(), x.data(), sizeof(float) * rows * x.cols());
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

Heatmap heatmap_from_support(const HeatmapGeometry& g, const I64Array& index, const F32Array& values) {
  if (index.size() != values.size())
    throw InputError("heatmap: " + std::to_string(index.size()) + " support indices for " +
                     std::to_string(values.size()) + " values");
  const int64_t pixels = static_cast<int64_t>(g.rows) * g.cols;
  Heatmap h;
  h.reset(g);
  const int64_t* ix = index.data();
  const float* v = values.data();
  for (py::ssize_t i = 0; i < index.size(); ++i) {
    if (ix[i] < 0 || ix[i] >= pixels || (i > 0 && ix[i] <= ix[i - 1]))
      throw InputError("heatmap: support index " + std::to_string(ix[i]) + " at position " +
                       std::to_string(i) + " is outside the " + std::to_string(pixels) +
                       " pixels or not ascending");
    h.values[ix[i]] = v[i];
    h.support.push_back(static_cast<int>(ix[i]));
  }
  return h;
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

}  // namespace gohome::python
