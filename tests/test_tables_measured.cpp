// `ptp tables --measured` on a cheap subset (Table 2's rows 1 and 4 at 8 x D_min): the rendered
// counts against eq. (19) and the buses' own bandwidths.
#include <catch2/catch.hpp>

#include "models/bus/bus_spec.hpp"
#include "tb/tables.hpp"
#include "tb/tables_measured.hpp"
#include "models/util/error.hpp"

using namespace ptp;

TEST_CASE("tables --measured: rows 1 and 4 at 8 x D_min", "[tables][measured]") {
  TablesMeasuredOptions o;
  o.human = std::string(PTP_SOURCE_DIR) + "/../shared/meshes/human_smplx_neutral.obj";
  o.aircraft = std::string(PTP_SOURCE_DIR) + "/../shared/meshes/airplane_yahoojapan.obj";
  o.rows = {1, 4};
  o.dmin_scale = 8;
  o.quiet = true;
  const nlohmann::json j = run_tables_measured(o);
  const nlohmann::json& t = j["table2_measured"];
  REQUIRE(t.size() == 2);
  const auto& buses = bus::builtin_buses();
  for (const auto& r : t) {
    INFO("row " << r["row"]);
    const auto& prep = r["preparation"];
    // the aircraft scaled to 700 m2, the human as it is (1.837 m2)
    CHECK(prep["area_m2"].get<double>() == Approx(r["surface"] == "human" ? 1.837 : 700.0).epsilon(0.002));
    // eq. (1) at D_min = 8 x the paper's, gamma = (45 deg / 800)
    CHECK(prep["l_max_m"].get<double>() == Approx(2 * r["d_min_m"].get<double>() * std::tan(0.5 * M_PI / 4 / 800)));
    // no triangle with every edge <= L_max is larger than the equilateral one: eq. (19) bounds the UTS below
    const double uts = r["uts_triangles"].get<double>();
    CHECK(uts >= prep["eq19"].get<double>());
    CHECK(uts == prep["uts_triangles"].get<double>());
    CHECK(r["triangles_sent"].get<double>() <= uts);
    CHECK(r["triangles_sent"].get<double>() > 0.3 * uts);  // the surface fills the view
    CHECK(r["fb_bytes"].get<uint64_t>() == uint64_t(800 * 600 * r["n_sub"].get<int>()) * 8);
    CHECK(8.0 * r["stream_bytes"].get<double>() / r["triangles_sent"].get<double>() ==
          Approx(r["bits_per_triangle"].get<double>()));
    REQUIRE(r["buses"].size() == buses.size());
    for (std::size_t b = 0; b < buses.size(); ++b) {
      const auto& pb = r["buses"][b];
      CHECK(pb["bus"] == buses[b].name);
      // no bus carries the frame's payload faster than its bandwidth
      const double payload = r["stream_bytes"].get<double>() + r["fb_bytes"].get<double>();
      CHECK(pb["frame_ms"].get<double>() * 1e-3 >= payload / buses[b].effective_bytes_per_s());
    }
  }
  // the same rows at 16 x D_min: about a quarter of the triangles (eq. 19 goes with 1/D_min^2)
  o.dmin_scale = 16;
  o.rows = {1};
  const nlohmann::json j16 = run_tables_measured(o);
  const double r = j16["table2_measured"][0]["preparation"]["eq19"].get<double>() /
                   t[0]["preparation"]["eq19"].get<double>();
  CHECK(r == Approx(0.25));
  o.rows = {8};
  CHECK_THROWS_AS(run_tables_measured(o), Error);
}
