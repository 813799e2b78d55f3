// ptp tables: Table 1 simulated within 1 % of the paper, Table 2 reconstructed.
#include <cmath>
#include <cstdio>
#include <fstream>

#include <catch2/catch.hpp>

#include "models/util/error.hpp"
#include "tb/tables.hpp"

TEST_CASE("bus: tables reproduce Tables 1 and 2", "[bus][tables]") {
  ptp::TablesOptions o;
  o.quiet = true;
  o.json = "test_bus_tables.json";
  o.bits_per_triangle = {32};
  const nlohmann::json j = ptp::run_tables(o);
  // The JSON file holds the same.
  {
    std::ifstream in(o.json);
    REQUIRE(in);
    nlohmann::json f;
    in >> f;
    CHECK(f["table1"].size() == j["table1"].size());
  }
  std::remove(o.json.c_str());

  REQUIRE(j["table1"].size() == 6);
  for (const auto& r : j["table1"]) {
    INFO(r["bus"].get<std::string>());
    const double paper = r["paper_triangles"];
    const double sim = r["simulated_triangles"];
    const double comp = r["computed_triangles"];
    CHECK(std::abs(sim - paper) / paper < 0.01);
    CHECK(std::abs(comp - paper) / paper < 0.01);
    CHECK(sim <= comp);  // latency costs a little
    CHECK(std::abs(sim - comp) / comp < 1e-4);
    CHECK(r["simulated_at_bits"][0]["simulated_triangles"].get<double>() == Approx(sim / 2));
  }
  CHECK(j["table1"][0]["bus"] == "agp8x");
  CHECK(j["table1"][0]["paper_triangles"].get<double>() == 3.3e7);

  REQUIRE(j["table2"].size() == 7);
  const auto& t2 = j["table2"];
  // N_T from eq. (19): human 1.08e6, aircraft 4.19e6 (PAPER.md's reconstruction notes).
  CHECK(t2[0]["computed_n_t"].get<double>() == Approx(1.078e6).epsilon(1e-3));
  CHECK(t2[3]["computed_n_t"].get<double>() == Approx(4.193e6).epsilon(1e-3));
  // B_data in the paper's convention from its rounded N_T.
  CHECK(t2[0]["paper_b_data_from_paper_n_t_mib_s"].get<double>() == Approx(127.16).epsilon(1e-4));
  CHECK(t2[3]["paper_b_data_from_paper_n_t_mib_s"].get<double>() == Approx(485.51).epsilon(1e-4));
  // k of the split rule, and N_T^max against the paper.
  const int k[] = {0, 1, 0, 0, 1, 0, 0};
  for (int i = 0; i < 7; ++i) {
    INFO("row " << i + 1);
    CHECK(t2[i]["k"].get<int>() == k[i]);
    CHECK(std::abs(t2[i]["n_t_max_deviation_pct"].get<double>()) < 2.5);
    CHECK(std::abs(t2[i]["computed_p_surf_pct"].get<double>() - t2[i]["paper_p_surf_pct"].get<double>()) < 2.5);
    CHECK(t2[i]["simulated_stream_ms"].get<double>() > 0);
    CHECK(t2[i]["simulated_frame_ms"].get<double>() >= t2[i]["simulated_stream_ms"].get<double>());
  }
}

TEST_CASE("bus: tables refuse bad options", "[bus][tables]") {
  ptp::TablesOptions o;
  o.quiet = true;
  o.buses = {"isa16"};
  CHECK_THROWS_WITH(ptp::run_tables(o), Catch::Contains("unknown bus 'isa16'"));
  o.buses.clear();
  o.timing = "ca";
  CHECK_THROWS_WITH(ptp::run_tables(o), Catch::Contains("unknown timing"));
  o.timing = "lt";
  o.frame_ms = 0;
  CHECK_THROWS_WITH(ptp::run_tables(o), Catch::Contains("--frame-ms"));
  o.frame_ms = 33;
  o.bits_per_triangle = {-1};
  CHECK_THROWS_WITH(ptp::run_tables(o), Catch::Contains("--bits-per-triangle"));
}
