// encircle report RUN_DIR: writes RUN_DIR/report.html from metrics.csv and summary.json and prints
// the summary with the paper's success criteria (seed 000 §IV-C), pass/fail per criterion. A stereo
// NBV run (RUN_DIR/stereo_metrics.csv, whose report stereo_metrics wrote): issue 11's goals.
#include <cmath>
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/report.hpp"
#include "encircle/metrics/summary.hpp"
#include "encircle/stereo_metrics/stereo_metrics.hpp"

namespace {
void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("report", "write RUN_DIR/report.html and print the success criteria");
  auto dir = std::make_shared<std::string>();
  auto check = std::make_shared<bool>(false);
  cmd->add_option("run_dir", *dir, "run directory (metrics.csv, summary.json)")->required()->check(CLI::ExistingDirectory);
  cmd->add_flag("--check", *check, "exit 1 unless every success criterion passes");
  cmd->callback([=, &exit_code] {
    try {
      // A stereo NBV run (stereo_metrics wrote summary.json, stereo_metrics.csv and report.html):
      // its goals (issue 11), the required ones per the summary's goal set.
      if (std::filesystem::exists(std::filesystem::path(*dir) / "stereo_metrics.csv")) {
        namespace sm = encircle::stereo_metrics;
        const auto summary = sm::read_stereo_summary(std::filesystem::path(*dir) / "summary.json");
        const auto goals = sm::stereo_goals(summary);
        std::cout << sm::format_stereo_goals(goals, summary.goals);
        std::cout << summary.nbv_iterations << " views fused\nreport: "
                  << (std::filesystem::path(*dir) / "report.html").string() << "\n";
        const bool pass = sm::stereo_goals_pass(goals);
        std::cout << (pass ? "ALL REQUIRED GOALS MET\n" : "SOME REQUIRED GOALS NOT MET\n");
        if (*check && !pass) exit_code = 1;
        return;
      }
      const auto path = encircle::metrics::write_report(*dir);
      const auto summary = encircle::metrics::read_summary_json(*dir + "/summary.json");
      const auto results = encircle::metrics::evaluate_success(summary, encircle::metrics::SuccessCriteria{});
      for (const auto& e : summary.dropouts) {
        std::cout << "dropout: " << e.robot << " (host " << e.host << ") silent from " << e.time_s << " s"
                  << (std::isnan(e.rejoined_s) ? std::string(", never back")
                                               : ", back at " + std::to_string(e.rejoined_s) + " s")
                  << ": criteria judged on the remaining team (whole team: min robot-robot "
                  << summary.min_robot_robot_distance_m << " m, mean |ratio error| " << summary.errors.ratio.mean
                  << ", max |neighbour error| " << encircle::rad_to_deg(summary.errors.neighbour_rad.max)
                  << " deg, >= 2 cameras " << 100.0 * summary.frac_time_target_seen_by_2plus << " %)\n";
      }
      std::cout << encircle::metrics::format_criteria_table(results);
      std::cout << "duration " << summary.duration_s << " s simulated, " << summary.realtime_factor
                << "x real time\nreport: " << path << "\n";
      const bool pass = encircle::metrics::all_pass(results);
      std::cout << (pass ? "ALL CRITERIA PASS\n" : "SOME CRITERIA FAIL\n");
      if (*check && !pass) exit_code = 1;
    } catch (const std::exception& e) {
      std::cerr << "report: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
