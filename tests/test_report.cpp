// The run report: scans.tsv read back, the page's table, plots, map data and configuration,
// rebuilt by `a1slam report`, and loaded in a real browser (headless Chromium) where one is
// installed.
#include <cairo.h>
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/report.hpp"
#include "a1slam/io/scan_records.hpp"
#include "a1slam/io/tum.hpp"
#include "cli_process.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

using test::cli;

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::string error_of(const std::string& text) {
  try {
    io::parse_scan_records(text, "scans.tsv");
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ScanRecords, ReadBackAsWritten) {
  std::vector<ScanRecord> records(3);
  records[0].time = 10.0;
  records[1] = {10.1,
                {120.5, 3400.25, 80.0, 3700.0},
                11,
                9,
                140,
                0.0123,
                Anchor::correlative,
                true,
                false,
                false,
                0};
  records[2] = {10.2, {1.0, 2.0, 3.0, 6.0}, 12, 0, 0, 0.0, Anchor::prediction, false, true, true,
                2};
  const auto back = io::parse_scan_records(io::format_scan_records(records), "scans.tsv");
  ASSERT_EQ(back.size(), records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_DOUBLE_EQ(back[i].time, records[i].time);
    EXPECT_EQ(back[i].anchor, records[i].anchor);
    EXPECT_EQ(back[i].registrations, records[i].registrations);
    EXPECT_EQ(back[i].factors, records[i].factors);
    EXPECT_EQ(back[i].iterations, records[i].iterations);
    EXPECT_NEAR(back[i].fitness, records[i].fitness, 1e-9);
    EXPECT_EQ(back[i].keyframe, records[i].keyframe);
    EXPECT_EQ(back[i].motion_only, records[i].motion_only);
    EXPECT_EQ(back[i].turn_hypothesis, records[i].turn_hypothesis);
    EXPECT_EQ(back[i].loop_closures, records[i].loop_closures);
    EXPECT_NEAR(back[i].timings.registration, records[i].timings.registration, 0.051);
    EXPECT_NEAR(back[i].timings.total, records[i].timings.total, 0.051);
  }
  EXPECT_TRUE(back[1].recovered());
  EXPECT_TRUE(back[2].recovered());  // a turn-rate hypothesis
  EXPECT_FALSE(back[0].recovered());
}

TEST(ScanRecords, BadLinesAreErrorsNamingTheLine) {
  const std::string header = io::format_scan_records({});
  const std::string good = "0\t1.0\tprediction\t1\t0\t0\t3\t3\t30\t0.01\t0\t1\t2\t3\t6\n";
  ASSERT_EQ(error_of(header + good), "no error");
  EXPECT_NE(error_of("t x y\n" + good).find("scans.tsv:1: not the header"), std::string::npos);
  EXPECT_NE(error_of(header + "1" + good.substr(1)).find("scans.tsv:2: expected scan 0"),
            std::string::npos);
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string line = good;
    line.replace(line.find(from), from.size(), to);
    return error_of(header + line);
  };
  EXPECT_NE(with("prediction", "guess").find("scans.tsv:2: unknown anchor 'guess'"),
            std::string::npos);
  EXPECT_NE(with("\t1\t0\t0\t", "\t2\t0\t0\t").find("expected 0 or 1"), std::string::npos);
  EXPECT_NE(with("0.01", "-0.01").find("expected a finite value >= 0"), std::string::npos);
  EXPECT_NE(with("0.01", "nan").find("expected a finite value >= 0"), std::string::npos);
  EXPECT_NE(with("1.0", "inf").find("non-finite time"), std::string::npos);
  EXPECT_NE(with("\t6\n", "\t6\t7\n").find("more fields"), std::string::npos);
  EXPECT_NE(with("\t6\n", "\n").find("line ends early"), std::string::npos);
  const std::string second = "1\t0.5" + good.substr(good.find("\tprediction"));
  EXPECT_NE(error_of(header + good + second).find("scans.tsv:3: time 0.5 is before"),
            std::string::npos);
}

// One simulated run, with ground truth, shared by the report tests.
struct SimulatedRun {
  test::TempDir dir;
  std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  test::CliResult run;
  SimulatedRun() {
    cli("simulate --preset office_loop --duration 20 -o " + sim);
    run = cli("run " + sim + "/scans.log -q -o " + out + " --ground-truth " + sim +
              "/ground_truth.tum");
  }
};

const SimulatedRun& simulated_run() {
  static const SimulatedRun run;
  return run;
}

TEST(Report, SummaryPlotsMapAndConfigurationOfARun) {
  const SimulatedRun& r = simulated_run();
  ASSERT_EQ(r.run.code, 0) << r.run.output;
  const std::string html = io::read_file(r.out + "/report.html");
  const auto stats = nlohmann::json::parse(io::read_file(r.out + "/stats.json"));
  const auto records = io::read_scan_records(r.out + "/scans.tsv");
  ASSERT_EQ(records.size(), stats["scans"]["used"].get<std::size_t>());
  // The summary table's figures, from the run's files.
  for (const std::string row :
       {"input", "duration", "scans", "time per scan: total", "time per scan: registration",
        "registrations", "motion model only", "recoveries", "map", "peak memory", "APE (final)",
        "RPE per 1 m", "tracking (0.1 m / 2 deg)"})
    EXPECT_NE(html.find("<th>" + row + "</th>"), std::string::npos) << row;
  EXPECT_NE(html.find(fmt::format("<td>{} used of {} read", records.size(), records.size())),
            std::string::npos);
  // The tracking row names what its bad pairs got wrong, as `eval tracking` does.
  const auto tracking_row = html.find("<th>tracking (0.1 m / 2 deg)</th>");
  ASSERT_NE(tracking_row, std::string::npos);
  const std::string tracking_cell =
      html.substr(tracking_row, html.find("</tr>", tracking_row) - tracking_row);
  EXPECT_NE(tracking_cell.find("turn "), std::string::npos) << tracking_cell;
  EXPECT_NE(tracking_cell.find(", sideways "), std::string::npos) << tracking_cell;
  // Plots over the run: stages, factors, iterations, fitness, and the APE with ground truth.
  EXPECT_EQ(occurrences(html, "<svg class=\"plot\""), 5u);
  EXPECT_NE(html.find("APE of the final trajectory"), std::string::npos);
  std::size_t recovered = 0;
  for (const auto& record : records) recovered += record.recovered() ? 1 : 0;
  if (recovered > 0) {
    EXPECT_NE(html.find(fmt::format("recovery ({} scans)", recovered)), std::string::npos);
  }
  // The map's data: one pose and outcome per used scan, at the trajectory's poses.
  const auto data = test::report_data(html);
  ASSERT_TRUE(data.is_object());
  ASSERT_EQ(data["scans"]["t"].size(), records.size());
  const Trajectory trajectory = io::read_tum(r.out + "/trajectory.tum");
  EXPECT_NEAR(data["scans"]["x"].back().get<double>(), trajectory.poses().back().pose.x(), 1e-3);
  EXPECT_FALSE(data["map"].is_null());
  EXPECT_EQ(data["truth"].size(), io::read_tum(r.sim + "/ground_truth.tum").size());
  EXPECT_NE(html.find("<img id=\"map-image\" alt=\"\" hidden src=\"data:image/png;base64,iVBOR"),
            std::string::npos);
  // The configuration as YAML in a collapsed block; stats.json linked, not dumped.
  EXPECT_NE(html.find("<details><summary>the settings of this run"), std::string::npos);
  EXPECT_NE(html.find("window:\n  size: 12"), std::string::npos);
  EXPECT_NE(html.find("<a href=\"stats.json\">stats.json</a>"), std::string::npos);
  EXPECT_EQ(html.find("\"registrations\": {"), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);  // nothing from a network
}

TEST(Report, RebuiltFromTheRunsFilesByTheReportCommand) {
  const SimulatedRun& r = simulated_run();
  ASSERT_EQ(r.run.code, 0) << r.run.output;
  test::TempDir copy;
  std::filesystem::copy(r.out, copy.path(), std::filesystem::copy_options::recursive);
  const std::string dir = copy.path().string();
  const std::string original = io::read_file(dir + "/report.html");
  std::filesystem::remove(dir + "/report.html");
  // The run's own --ground-truth is found again through stats.json.
  const auto rebuilt = cli("report " + dir);
  ASSERT_EQ(rebuilt.code, 0) << rebuilt.output;
  EXPECT_NE(rebuilt.output.find("scored against " + r.sim + "/ground_truth.tum"), std::string::npos)
      << rebuilt.output;
  EXPECT_EQ(io::read_file(dir + "/report.html"), original);
  // Another reference: the odometry, which is worse than the run.
  ASSERT_EQ(cli("report " + dir + " --ground-truth " + r.sim + "/odometry.tum").code, 0);
  EXPECT_NE(io::read_file(dir + "/report.html"), original);

  const auto missing = cli("report " + (copy / "nowhere").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.output.find("no stats.json: not the output directory of an a1slam run"),
            std::string::npos)
      << missing.output;
  std::string scans = io::read_file(dir + "/scans.tsv");
  scans.replace(scans.find("\tprediction\t"), 12, "\tpredicted\t");
  io::write_file_atomic(dir + "/scans.tsv", scans);
  const auto corrupt = cli("report " + dir);
  EXPECT_EQ(corrupt.code, 1);
  EXPECT_NE(corrupt.output.find(dir + "/scans.tsv:"), std::string::npos) << corrupt.output;
  EXPECT_NE(corrupt.output.find("unknown anchor 'predicted'"), std::string::npos);
}

TEST(Report, AnInterruptedOrOlderRunSaysSo) {
  const SimulatedRun& r = simulated_run();
  ASSERT_EQ(r.run.code, 0) << r.run.output;
  test::TempDir copy;
  std::filesystem::copy(r.out, copy.path(), std::filesystem::copy_options::recursive);
  auto stats = nlohmann::json::parse(io::read_file((copy / "stats.json").string()));
  stats["interrupted"] = true;
  io::write_file_atomic(copy / "stats.json", stats.dump());
  std::filesystem::remove(copy / "scans.tsv");  // as an earlier version's run left it
  const std::string html = io::format_run_report(copy.path(), {});
  EXPECT_NE(html.find("This run was stopped by a signal"), std::string::npos);
  EXPECT_NE(html.find("No per-scan records (scans.tsv)"), std::string::npos);
  EXPECT_EQ(occurrences(html, "<svg class=\"plot\""), 0u);
  // The map still shows the trajectory's poses.
  EXPECT_EQ(test::report_data(html)["scans"]["t"].size(),
            io::read_tum(copy / "trajectory.tum").size());
}

// ---- In a real browser --------------------------------------------------------------------

std::string chromium() {
  for (const char* path : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (std::filesystem::exists(path)) return path;
  }
  return "";
}

// Headless Chromium on `url`, its output in `out`, its log (the page's console) in `log`.
int run_chromium(const std::string& flags, const std::string& url, const test::TempDir& profile,
                 const std::filesystem::path& out, const std::filesystem::path& log) {
  const std::string command = fmt::format(
      "timeout 120 {} --headless --no-sandbox --disable-gpu --disable-dev-shm-usage "
      "--no-first-run --user-data-dir={} --enable-logging=stderr --v=0 {} '{}' >{} 2>{}",
      chromium(), (profile / "profile").string(), flags, url, out.string(), log.string());
  return std::system(command.c_str());
}

// Share of pixels that are not the page's white, and the number of distinct colours.
std::pair<double, std::size_t> picture_content(const std::filesystem::path& png) {
  cairo_surface_t* image = cairo_image_surface_create_from_png(png.c_str());
  if (cairo_surface_status(image) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(image);
    return {0.0, 0};
  }
  const int w = cairo_image_surface_get_width(image), h = cairo_image_surface_get_height(image);
  const int stride = cairo_image_surface_get_stride(image);
  const unsigned char* data = cairo_image_surface_get_data(image);
  std::size_t coloured = 0;
  std::set<std::uint32_t> colours;
  for (int y = 0; y < h; ++y) {
    const auto* row =
        reinterpret_cast<const std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y) * stride);
    for (int x = 0; x < w; ++x) {
      const std::uint32_t rgb = row[x] & 0xffffff;
      if (rgb != 0xffffff) ++coloured;
      if (colours.size() < 1000) colours.insert(rgb);
    }
  }
  cairo_surface_destroy(image);
  return {static_cast<double>(coloured) / (static_cast<double>(w) * h), colours.size()};
}

TEST(Report, LoadsInARealBrowserWithoutErrorsAndZooms) {
  if (chromium().empty())
    GTEST_SKIP() << "Chromium is not installed (apt-get install chromium; make test installs it)";
  const SimulatedRun& r = simulated_run();
  ASSERT_EQ(r.run.code, 0) << r.run.output;
  test::TempDir tmp;
  const std::string url = "file://" + r.out + "/report.html";
  // The page's self-test zooms the map as a user's wheel would and reports the view before
  // and after, what the canvas shows, and any error the page caught.
  ASSERT_EQ(run_chromium("--virtual-time-budget=10000 --dump-dom", url + "#selftest", tmp,
                         tmp / "dom.html", tmp / "console.log"),
            0)
      << io::read_file(tmp / "console.log");
  const std::string dom = io::read_file(tmp / "dom.html");
  const std::string open = "<pre id=\"selftest\" hidden=\"\">";
  const auto begin = dom.find(open);
  ASSERT_NE(begin, std::string::npos) << dom.substr(0, 2000);
  const auto end = dom.find("</pre>", begin);
  const auto result =
      nlohmann::json::parse(dom.substr(begin + open.size(), end - begin - open.size()));
  EXPECT_TRUE(result["errors"].empty()) << result.dump();
  EXPECT_EQ(result["scans"], io::read_scan_records(r.out + "/scans.tsv").size());
  EXPECT_TRUE(result["map"].get<bool>());
  const auto &before = result["before"], &after = result["after"];
  EXPECT_NEAR(after["view"]["scale"].get<double>(), 2.0 * before["view"]["scale"].get<double>(),
              1e-9);
  EXPECT_NE(after["view"]["x0"], before["view"]["x0"]);
  EXPECT_NE(after["pixels"]["hash"], before["pixels"]["hash"]);  // the drawing changed
  EXPECT_GT(before["pixels"]["dark"].get<int>(), 500);           // the map's walls are drawn
  EXPECT_NE(result["described"].get<std::string>().find("scan 0, t = "), std::string::npos);
  // The console: the self-test's line is there (so the log is read), and no error.
  const std::string console = io::read_file(tmp / "console.log");
  EXPECT_NE(console.find("a1slam selftest"), std::string::npos) << console;
  std::istringstream lines(console);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(":CONSOLE") == std::string::npos) continue;
    EXPECT_EQ(line.find("Uncaught"), std::string::npos) << line;
    EXPECT_EQ(line.find("ERROR:CONSOLE"), std::string::npos) << line;
  }
  // A screenshot of the page is not blank: the table, the map and the plots are drawn.
  ASSERT_EQ(run_chromium("--hide-scrollbars --window-size=1100,1800 --screenshot=" +
                             (tmp / "report.png").string(),
                         url, tmp, tmp / "shot.txt", tmp / "shot.log"),
            0)
      << io::read_file(tmp / "shot.log");
  const auto [coloured, colours] = picture_content(tmp / "report.png");
  EXPECT_GT(coloured, 0.15);
  EXPECT_GT(colours, 20u);
}

}  // namespace
}  // namespace a1slam
