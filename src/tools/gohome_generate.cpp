// gohome_generate: writes a synthetic scene as a lanelet2 OSM map and an INTERACTION track CSV.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <string>

#include "gohome/errors.hpp"
#include "gohome/sim/synthetic.hpp"

#include "cli.hpp"

namespace {

const char* kUsage =
    "usage: gohome_generate --out-dir DIR [options]\n"
    "\n"
    "Writes DIR/<name>.osm (lanelet2 map, lat/lon of the INTERACTION UTM projection at origin\n"
    "(0, 0)) and DIR/<name>_tracks.csv (INTERACTION track file) of a synthetic scene.\n"
    "\n"
    "options:\n"
    "  --layout L        straight | curve | intersection4 | intersection_t | merge | roundabout | grid\n"
    "                    (default intersection4)\n"
    "  --grid BXxBY      junctions of the grid layout, e.g. 3x2 (default 2x2)\n"
    "  --seed N          random seed (default 0)\n"
    "  --agents N        vehicles (default 10)\n"
    "  --pedestrians N   pedestrians beside the road (default 0)\n"
    "  --duration S      seconds of tracks (default 8)\n"
    "  --dt S            sample period, a multiple of 0.1 s (default 0.1)\n"
    "  --noise M         position noise std in metres (default 0.05)\n"
    "  --name NAME       file name stem (default <layout>_seed<seed>)\n"
    "  --out-dir DIR     output folder, created if missing (required)\n"
    "  --help            this text\n";

// "BXxBY" of --grid, e.g. 3x2.
void parse_grid(gohome::cli::Args& args, int& bx, int& by) {
  const std::string v = args.value();
  const size_t x = v.find('x');
  long long a = 0, b = 0;
  if (x != std::string::npos && gohome::cli::parse_integer(v.substr(0, x), a) &&
      gohome::cli::parse_integer(v.substr(x + 1), b) && a > 0 && b > 0) {
    bx = static_cast<int>(a);
    by = static_cast<int>(b);
    return;
  }
  args.fail("--grid expects BXxBY with positive integers, e.g. 3x2, got '" + v + "'");
}

}  // namespace

int main(int argc, char** argv) {
  namespace gs = gohome::synthetic;
  gs::Options opt;
  std::string layout = "intersection4", out_dir, name;
  int grid_x = 2, grid_y = 2;
  gohome::cli::Args args("gohome_generate", argc, argv);
  constexpr long long kMaxCount = 100000;
  while (args.next()) {
    const std::string& flag = args.flag();
    if (args.help()) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (flag == "--layout") layout = args.value();
    else if (flag == "--grid") parse_grid(args, grid_x, grid_y);
    else if (flag == "--seed") opt.seed = static_cast<uint64_t>(args.integer(0, std::numeric_limits<long long>::max()));
    else if (flag == "--agents") opt.num_agents = static_cast<int>(args.integer(0, kMaxCount));
    else if (flag == "--pedestrians") opt.num_pedestrians = static_cast<int>(args.integer(0, kMaxCount));
    else if (flag == "--duration") opt.duration = args.number();
    else if (flag == "--dt") opt.dt = args.number();
    else if (flag == "--noise") opt.position_noise = args.number();
    else if (flag == "--name") name = args.value();
    else if (flag == "--out-dir") out_dir = args.value();
    else args.unknown();
  }
  if (out_dir.empty()) args.fail("--out-dir is required");
  if (name.empty()) name = layout + "_seed" + std::to_string(opt.seed);
  // Scene::current_time must lie within the tracks; keep the default unless it cannot.
  if (opt.current_time > opt.duration) opt.current_time = opt.duration;
  try {
    gohome::Scene scene;
    if (layout == "grid") {
      scene = gs::generate_grid(grid_x, grid_y, opt);
    } else {
      opt.layout = gs::layout_from_string(layout);
      scene = gs::generate(opt);
    }
    std::filesystem::create_directories(out_dir);
    const std::string osm = (std::filesystem::path(out_dir) / (name + ".osm")).string();
    const std::string csv = (std::filesystem::path(out_dir) / (name + "_tracks.csv")).string();
    gs::write_lanelet2_osm(osm, scene.lanelets);
    gs::write_interaction_csv(csv, scene.agents);
    if (static_cast<int>(scene.agents.size()) < opt.num_agents + opt.num_pedestrians)
      std::fprintf(stderr, "gohome_generate: warning: placed %zu of %d agents (the map is full)\n",
                   scene.agents.size(), opt.num_agents + opt.num_pedestrians);
    std::printf("%s: %zu lanelets\n%s: %zu agents\n", osm.c_str(), scene.lanelets.size(), csv.c_str(),
                scene.agents.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gohome_generate: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
