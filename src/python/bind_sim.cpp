// The synthetic scene generator (gohome_sim).
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "convert.hpp"
#include "gohome/sim/synthetic.hpp"

namespace gohome::python {

using namespace gohome;

void bind_sim(py::module_& m) {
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

}  // namespace gohome::python
