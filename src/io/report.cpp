#include "a1slam/io/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/io/map_files.hpp"
#include "a1slam/io/scan_records.hpp"
#include "a1slam/io/tum.hpp"
#include "plot_ticks.hpp"

namespace a1slam::io {

namespace {

using nlohmann::json;

// The map image keeps one pixel per cell up to this side; larger maps are drawn in blocks.
constexpr int kMapImageSide = 4096;
// A plot has at most this many columns of data; longer runs are drawn as per-column envelopes.
constexpr std::size_t kPlotColumns = 900;
constexpr double kPlotWidth = 900.0, kPlotHeight = 170.0, kPlotLeft = 60.0, kPlotTop = 28.0,
                 kPlotBottom = 24.0;

std::string base64(const std::string& in) {
  static constexpr char table[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    std::uint32_t n = static_cast<std::uint8_t>(in[i]) << 16;
    if (i + 1 < in.size()) n |= static_cast<std::uint8_t>(in[i + 1]) << 8;
    if (i + 2 < in.size()) n |= static_cast<std::uint8_t>(in[i + 2]);
    out += table[(n >> 18) & 63];
    out += table[(n >> 12) & 63];
    out += i + 1 < in.size() ? table[(n >> 6) & 63] : '=';
    out += i + 2 < in.size() ? table[n & 63] : '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Rounded for the page: a millimetre (or millisecond) is finer than anything drawn.
double rounded(double v) { return std::round(v * 1000.0) / 1000.0; }

// What a run left in its directory, as the report reads it.
struct RunFiles {
  json stats;
  std::vector<ScanRecord> scans;  // empty for a run without scans.tsv
  Trajectory trajectory;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> loops;  // the closures' two ends
  std::optional<MapServerMap> map;
  std::vector<std::string> present;  // the output files there, for the links
};

RunFiles read_run_files(const std::filesystem::path& dir) {
  RunFiles run;
  const std::filesystem::path stats = dir / "stats.json";
  if (!std::filesystem::exists(stats))
    throw InputError(dir.string() + ": no stats.json: not the output directory of an a1slam run");
  try {
    run.stats = json::parse(read_file(stats));
  } catch (const json::exception& e) {
    throw InputError(stats.string() + ": not JSON: " + e.what());
  }
  if (!run.stats.is_object()) throw InputError(stats.string() + ": not a JSON object");
  for (const char* name : {"stats.json", "scans.tsv", "trajectory.tum", "online.tum", "graph.g2o",
                           "map.yaml", "map.pgm", "map.png", "session.a1s"}) {
    if (std::filesystem::exists(dir / name)) run.present.emplace_back(name);
  }
  if (std::filesystem::exists(dir / "scans.tsv")) run.scans = read_scan_records(dir / "scans.tsv");
  if (std::filesystem::exists(dir / "trajectory.tum"))
    run.trajectory = read_tum(dir / "trajectory.tum");
  if (std::filesystem::exists(dir / "graph.g2o")) {
    const PoseGraph graph = read_g2o(dir / "graph.g2o");
    for (const Factor& f : graph.factors()) {
      if (f.kind == FactorKind::loop)
        run.loops.emplace_back(graph.pose(f.from).translation(), graph.pose(f.to).translation());
    }
  }
  if (std::filesystem::exists(dir / "map.yaml")) run.map = read_map_server(dir / "map.yaml");
  return run;
}

// stats.json's value at a path of keys, or null where a key is missing (an older run).
const json& at(const json& j, std::initializer_list<const char*> path) {
  static const json null;
  const json* node = &j;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return null;
    node = &(*node)[key];
  }
  return *node;
}

double number(const json& j, std::initializer_list<const char*> path) {
  const json& v = at(j, path);
  return v.is_number() ? v.get<double>() : 0.0;
}

std::string text(const json& j, std::initializer_list<const char*> path) {
  const json& v = at(j, path);
  return v.is_string() ? v.get<std::string>() : "";
}

// "3 reason, 1 other" from a count object; `none` when it is empty.
std::string counts(const json& j, const std::string& none = "none") {
  std::vector<std::string> parts;
  if (j.is_object()) {
    for (const auto& [key, n] : j.items()) {
      if (n.is_number() && n.get<double>() > 0)
        parts.push_back(fmt::format("{} {}", n.dump(), key));
    }
  }
  return parts.empty() ? none : fmt::format("{}", fmt::join(parts, ", "));
}

using Rows = std::vector<std::pair<std::string, std::string>>;

void add_timing_rows(const json& stats, Rows* rows) {
  for (const char* stage : {"total", "preprocess", "registration", "solve"}) {
    const json& t = at(stats, {"timing_us", stage});
    if (!t.is_object() || t.empty()) continue;
    rows->emplace_back(
        fmt::format("time per scan: {}", stage),
        fmt::format("median {:.2f} ms, p99 {:.2f} ms, max {:.2f} ms", number(t, {"p50"}) / 1000.0,
                    number(t, {"p99"}) / 1000.0, number(t, {"max"}) / 1000.0));
  }
}

Rows summary_rows(const RunFiles& run) {
  const json& s = run.stats;
  Rows rows{{"input", text(s, {"input"})}};
  if (!text(s, {"reader"}).empty()) rows.emplace_back("reader", text(s, {"reader"}));
  const double duration = number(s, {"log_duration_s"}), wall = number(s, {"wall_time_s"});
  const double used = number(s, {"scans", "used"});
  rows.emplace_back(
      "duration",
      fmt::format("{:.1f} s of data in {:.2f} s: {:.1f}x real time, {:.2f} ms per scan", duration,
                  wall, number(s, {"real_time_factor"}), used > 0 ? 1000.0 * wall / used : 0.0));
  rows.emplace_back("scans",
                    fmt::format("{:.0f} used of {:.0f} read (not used: {}); {:.0f} keyframes", used,
                                number(s, {"scans", "read"}), counts(at(s, {"scans", "rejected"})),
                                number(s, {"scans", "keyframes"})));
  add_timing_rows(s, &rows);
  rows.emplace_back(
      "registrations",
      fmt::format(
          "{:.0f}: {:.0f} made skip factors; failed: {}; {:.0f} degenerate, {:.0f} poor fit; "
          "{:.0f} GICP iterations",
          number(s, {"registrations", "total"}), number(s, {"registrations", "skip_factors"}),
          counts(at(s, {"registrations", "failed"})), number(s, {"registrations", "degenerate"}),
          number(s, {"registrations", "poor_fit"}),
          number(s, {"registrations", "gicp_iterations"})));
  rows.emplace_back("window anchored by", counts(at(s, {"front_end", "anchors"})));
  rows.emplace_back("correlative matcher", counts(at(s, {"front_end", "correlative"}), "not run"));
  std::size_t recovered = 0;
  for (const ScanRecord& r : run.scans) recovered += r.recovered() ? 1 : 0;
  rows.emplace_back(
      "motion model only",
      fmt::format("{:.0f} scans held by the motion model alone ({:.0f} of them along a free "
                  "direction at the measured velocity); {:.0f} standing still; {:.0f} "
                  "odometry jumps left out",
                  number(s, {"motion", "motion_only_scans"}),
                  number(s, {"motion", "held_along_free_direction"}),
                  number(s, {"motion", "standing_still_scans"}),
                  number(s, {"motion", "odometry_jumps"})));
  rows.emplace_back(
      "recoveries",
      run.scans.empty()
          ? fmt::format("{:.0f} turn-rate hypotheses", number(s, {"motion", "turn_hypotheses"}))
          : fmt::format("{} scans placed by the correlative matcher, a yaw search or "
                        "a turn-rate hypothesis",
                        recovered));
  if (number(s, {"loops", "searches"}) > 0) {
    rows.emplace_back(
        "loop closures",
        fmt::format("{:.0f} accepted of {:.0f} candidates (rejected: {}); {:.0f} weighed out by "
                    "the back end; {:.0f} global solves, {:.2f} s",
                    number(s, {"loops", "accepted"}), number(s, {"loops", "candidates"}),
                    counts(at(s, {"loops", "rejected"})), number(s, {"loops", "outliers_in_graph"}),
                    number(s, {"loops", "global_solves"}),
                    number(s, {"loops", "global_solve_seconds"})));
  }
  if (run.map) {
    rows.emplace_back("map", fmt::format("{} x {} cells of {} m", run.map->width, run.map->height,
                                         run.map->resolution));
  } else {
    const std::string error = text(s, {"map", "error"});
    rows.emplace_back("map", "none" + (error.empty() ? std::string() : ": " + error));
  }
  if (number(s, {"map", "left_out_keyframes"}) > 0) {
    rows.emplace_back("map: left out",
                      fmt::format("{:.0f} keyframes: {}", number(s, {"map", "left_out_keyframes"}),
                                  text(s, {"map", "left_out_reason"})));
  }
  rows.emplace_back("peak memory", fmt::format("{:.0f} MiB", number(s, {"peak_memory_mib"})));
  rows.emplace_back("threads", fmt::format("{:.0f}", number(s, {"threads"})));
  return rows;
}

// The reference in the map's frame, its scores added to the rows, and the APE over time.
struct Truth {
  Trajectory in_map;
  std::vector<double> ape_times, ape_errors;
};

std::optional<Truth> score_truth(const RunFiles& run, const ReportOptions& options, Rows* rows) {
  if (!options.ground_truth) return std::nullopt;
  const std::string name =
      options.ground_truth_name.empty() ? "ground truth" : options.ground_truth_name;
  rows->emplace_back("ground truth", name);
  Truth truth;
  try {
    const eval::ApeResult ape = eval::ape(*options.ground_truth, run.trajectory, 0.05);
    const SE2 to_map = ape.alignment.inverse();
    for (const auto& p : options.ground_truth->poses())
      truth.in_map.push_back(p.time, to_map * p.pose);
    truth.ape_times = ape.times;
    truth.ape_errors = ape.translation_errors;
    rows->emplace_back("APE (final)",
                       fmt::format("rmse {:.4f} m, max {:.4f} m, rotation rmse {:.3f} deg over {} "
                                   "poses (SE(2)-aligned)",
                                   ape.translation.rmse, ape.translation.max, ape.rotation.rmse,
                                   ape.translation.count));
  } catch (const std::invalid_argument& e) {
    rows->emplace_back("APE (final)", std::string("not scored: ") + e.what());
    return std::nullopt;
  }
  try {
    const eval::RpeResult rpe =
        eval::rpe(*options.ground_truth, run.trajectory, 1.0, eval::DeltaUnit::meters, 0.05);
    rows->emplace_back("RPE per 1 m",
                       fmt::format("rmse {:.4f} m, {:.3f} deg over {} pairs", rpe.translation.rmse,
                                   rpe.rotation.rmse, rpe.translation.count));
  } catch (const std::invalid_argument& e) {
    rows->emplace_back("RPE per 1 m", std::string("not scored: ") + e.what());
  }
  try {
    const eval::TrackingResult t =
        eval::tracking(*options.ground_truth, run.trajectory, 0.1, 2.0, 0.05);
    rows->emplace_back(
        "tracking (0.1 m / 2 deg)",
        fmt::format("{} of {} consecutive pairs beyond the bounds ({:.1f} %: {}); worst at {:.2f} "
                    "s: {:.3f} m, {:.2f} deg",
                    t.bad, t.pairs, 100.0 * t.bad_share, t.faults.describe(), t.worst.t1,
                    t.worst.translation_error, t.worst.rotation_error));
  } catch (const std::invalid_argument& e) {
    rows->emplace_back("tracking (0.1 m / 2 deg)", std::string("not scored: ") + e.what());
  }
  return truth;
}

std::string table_html(const Rows& rows) {
  std::string html = "<table class=\"summary\">\n";
  for (const auto& [name, value] : rows)
    html += fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", html_escape(name), html_escape(value));
  return html + "</table>\n";
}

// ---- Plots over the run (inline SVG) ------------------------------------------------------

struct Series {
  std::string label, colour;
  std::vector<double> values;  // one per time of the plot
};

struct Mark {
  std::string label, colour;
  std::vector<double> times;
};

// Points of a polyline through each column's lowest and highest value, so that a spike in a
// long run survives the thinning.
std::string envelope_points(const std::vector<double>& times, const std::vector<double>& values,
                            double t0, double x_scale, double y_max) {
  const double plot_height = kPlotHeight - kPlotTop - kPlotBottom;
  const auto y_of = [&](double v) {
    return kPlotTop + plot_height * (1.0 - std::min(v, y_max) / y_max);
  };
  std::string points;
  std::size_t i = 0;
  while (i < times.size()) {
    const int column = static_cast<int>((times[i] - t0) * x_scale);
    double lo = values[i], hi = values[i];
    std::size_t j = i + 1;
    for (; j < times.size() && static_cast<int>((times[j] - t0) * x_scale) == column; ++j) {
      lo = std::min(lo, values[j]);
      hi = std::max(hi, values[j]);
    }
    const double x = kPlotLeft + column;
    fmt::format_to(std::back_inserter(points), "{:.1f},{:.1f} ", x, y_of(lo));
    if (hi != lo) fmt::format_to(std::back_inserter(points), "{:.1f},{:.1f} ", x, y_of(hi));
    i = j;
  }
  return points;
}

std::string svg_plot(const std::string& title, const std::string& unit,
                     const std::vector<double>& times, const std::vector<Series>& series,
                     const std::vector<Mark>& marks, double t0, double t1) {
  const double plot_width = kPlotWidth - kPlotLeft - 10.0;
  const double plot_height = kPlotHeight - kPlotTop - kPlotBottom;
  const double span = std::max(t1 - t0, 1e-6);
  const double x_scale = std::min(plot_width, static_cast<double>(kPlotColumns)) / span;
  double y_max = 0.0;
  for (const auto& s : series) {
    for (const double v : s.values) y_max = std::max(y_max, v);
  }
  y_max = y_max > 0.0 ? y_max * 1.05 : 1.0;
  std::string svg = fmt::format(
      "<svg class=\"plot\" viewBox=\"0 0 {0} {1}\" width=\"{0}\" height=\"{1}\" role=\"img\" "
      "aria-label=\"{2}\">\n"
      "<text x=\"{3}\" y=\"16\" class=\"title\">{2}</text>\n"
      "<rect x=\"{3}\" y=\"{4}\" width=\"{5:.1f}\" height=\"{6:.1f}\" class=\"frame\"/>\n",
      kPlotWidth, kPlotHeight, html_escape(title), kPlotLeft, kPlotTop, plot_width, plot_height);
  const double y_step = tick_step(y_max);
  for (double y = 0.0; y <= y_max + 1e-12; y += y_step) {
    const double py = kPlotTop + plot_height * (1.0 - y / y_max);
    svg += fmt::format(
        "<line x1=\"{0}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" class=\"grid\"/>"
        "<text x=\"{3}\" y=\"{4:.1f}\" class=\"tick\" text-anchor=\"end\">{5:g}</text>\n",
        kPlotLeft, kPlotLeft + plot_width, py, kPlotLeft - 4, py + 4, y);
  }
  const double t_step = tick_step(span);
  for (double t = 0.0; t <= span + 1e-9; t += t_step) {
    svg += fmt::format(
        "<text x=\"{:.1f}\" y=\"{:.1f}\" class=\"tick\" text-anchor=\"middle\">{:g}"
        "</text>\n",
        kPlotLeft + t * x_scale, kPlotHeight - 8, t);
  }
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" class=\"tick\">s</text>\n",
                     kPlotLeft + plot_width - 8, kPlotHeight - 8);
  svg += fmt::format("<text x=\"4\" y=\"{:.1f}\" class=\"tick\">{}</text>\n", kPlotTop - 4,
                     html_escape(unit));
  double legend_x = kPlotLeft + 8.0 * static_cast<double>(title.size()) + 30.0;
  const auto legend = [&](const std::string& label, const std::string& colour) {
    svg += fmt::format(
        "<rect x=\"{0:.1f}\" y=\"8\" width=\"14\" height=\"4\" fill=\"{1}\"/>"
        "<text x=\"{2:.1f}\" y=\"14\" class=\"tick\">{3}</text>\n",
        legend_x, colour, legend_x + 18, html_escape(label));
    legend_x += 30.0 + 6.5 * static_cast<double>(label.size());
  };
  for (const auto& s : series) {
    svg += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1\" points=\"{}\"/>\n",
                       s.colour, envelope_points(times, s.values, t0, x_scale, y_max));
    if (series.size() > 1) legend(s.label, s.colour);
  }
  for (const auto& m : marks) {
    if (m.times.empty()) continue;
    std::string path;
    int last = -1;
    for (const double t : m.times) {
      const int column = static_cast<int>((t - t0) * x_scale);
      if (column == last) continue;
      last = column;
      fmt::format_to(std::back_inserter(path), "M{:.1f} {:.1f}v6", kPlotLeft + column + 0.5,
                     kPlotTop);
    }
    svg += fmt::format(
        "<path d=\"{}\" stroke=\"{}\" stroke-width=\"1.5\"><title>{} ({})</title>"
        "</path>\n",
        path, m.colour, html_escape(m.label), m.times.size());
  }
  return svg + "</svg>\n";
}

std::string plots_html(const RunFiles& run, const std::optional<Truth>& truth) {
  if (run.scans.empty()) {
    return "<p class=\"note\">No per-scan records (scans.tsv) in this run's directory: the plots "
           "need a run of a1slam with the report.</p>\n";
  }
  std::vector<double> times, total, registration, solve, preprocess, factors, registrations,
      iterations, fitness;
  Mark motion_only{"motion model only", "#e08000", {}}, recovery{"recovery", "#d01010", {}},
      loops{"loop closure", "#10a030", {}};
  for (const ScanRecord& r : run.scans) {
    times.push_back(r.time);
    total.push_back(r.timings.total / 1000.0);
    registration.push_back(r.timings.registration / 1000.0);
    solve.push_back(r.timings.solve / 1000.0);
    preprocess.push_back(r.timings.preprocess / 1000.0);
    factors.push_back(r.factors);
    registrations.push_back(r.registrations);
    iterations.push_back(r.iterations);
    fitness.push_back(r.fitness);
    if (r.motion_only) motion_only.times.push_back(r.time);
    if (r.recovered()) recovery.times.push_back(r.time);
    if (r.loop_closures > 0) loops.times.push_back(r.time);
  }
  const double t0 = times.front(), t1 = times.back();
  const std::vector<Mark> marks{motion_only, recovery, loops};
  std::string html = "<p class=\"legend\">Ticks along the top of each plot: ";
  bool any = false;
  for (const auto& m : marks) {
    if (m.times.empty()) continue;
    html += fmt::format("<span><i style=\"background:{}\"></i>{} ({} scans)</span>", m.colour,
                        html_escape(m.label), m.times.size());
    any = true;
  }
  if (!any) html += "none: no scan was held by the motion model alone or placed by a recovery";
  html += " &nbsp; Time: seconds into the run.</p>\n";
  html += svg_plot("Time per scan", "ms", times,
                   {{"total", "#202020", total},
                    {"registration", "#2060d0", registration},
                    {"solve", "#20a040", solve},
                    {"preprocess", "#a0a0a0", preprocess}},
                   marks, t0, t1);
  html +=
      svg_plot("Skip factors per scan", "count", times,
               {{"skip factors", "#2060d0", factors}, {"registrations", "#b0b0b0", registrations}},
               marks, t0, t1);
  html += svg_plot("GICP iterations per scan", "count", times, {{"", "#6040b0", iterations}}, marks,
                   t0, t1);
  html += svg_plot("Registration fitness (mean of the factors' registrations)", "m", times,
                   {{"", "#b04060", fitness}}, marks, t0, t1);
  if (truth && !truth->ape_times.empty()) {
    // The APE's own times: poses without a reference pose near them are not scored.
    html += svg_plot("APE of the final trajectory", "m", truth->ape_times,
                     {{"", "#d05010", truth->ape_errors}}, marks, t0, t1);
  }
  return html;
}

// ---- The map ------------------------------------------------------------------------------

// Everything the map's script draws, as JSON: the map image's place, every scan's pose and
// outcome, the loop closures and the reference.
json map_data(const RunFiles& run, const std::optional<Truth>& truth) {
  json data;
  data["map"] = nullptr;
  if (run.map) {
    int block = 1;
    const std::string png = map_server_png(*run.map, kMapImageSide, &block);
    data["map"] = {{"png", "data:image/png;base64," + base64(png)},
                   {"width", (run.map->width + block - 1) / block},
                   {"height", (run.map->height + block - 1) / block},
                   {"resolution", run.map->resolution * block},
                   {"origin", {run.map->origin[0], run.map->origin[1]}}};
  }
  json anchors = json::array();
  for (const Anchor a : {Anchor::none, Anchor::prediction, Anchor::correlative, Anchor::yaw_search})
    anchors.push_back(to_string(a));
  data["anchors"] = anchors;
  json scans = {{"t", json::array()},
                {"x", json::array()},
                {"y", json::array()},
                {"anchor", json::array()},
                {"registrations", json::array()},
                {"factors", json::array()},
                {"flags", json::array()}};
  if (!run.scans.empty()) {
    for (const ScanRecord& r : run.scans) {
      const auto pose = eval::nearest_pose(run.trajectory, r.time, 1e-3);
      if (!pose) continue;
      const Eigen::Vector2d p = run.trajectory[*pose].pose.translation();
      scans["t"].push_back(rounded(r.time));
      scans["x"].push_back(rounded(p.x()));
      scans["y"].push_back(rounded(p.y()));
      scans["anchor"].push_back(static_cast<int>(r.anchor));
      scans["registrations"].push_back(r.registrations);
      scans["factors"].push_back(r.factors);
      scans["flags"].push_back((r.keyframe ? 1 : 0) | (r.motion_only ? 2 : 0) |
                               (r.recovered() ? 4 : 0) | (r.loop_closures > 0 ? 8 : 0));
    }
  } else {
    for (const auto& p : run.trajectory.poses()) {  // no outcomes: the poses alone
      scans["t"].push_back(rounded(p.time));
      scans["x"].push_back(rounded(p.pose.x()));
      scans["y"].push_back(rounded(p.pose.y()));
    }
  }
  data["scans"] = scans;
  json loops = json::array();
  for (const auto& [a, b] : run.loops)
    loops.push_back({rounded(a.x()), rounded(a.y()), rounded(b.x()), rounded(b.y())});
  data["loops"] = loops;
  json reference = json::array();
  if (truth) {
    for (const auto& p : truth->in_map.poses())
      reference.push_back({rounded(p.pose.x()), rounded(p.pose.y())});
  }
  data["truth"] = reference;
  return data;
}

// Inside a <script> element nothing may read as "</script>"; "\/" is JSON for "/".
std::string script_safe(std::string json_text) {
  for (std::size_t at = json_text.find("</"); at != std::string::npos;
       at = json_text.find("</", at + 3))
    json_text.replace(at, 2, "<\\/");
  return json_text;
}

constexpr const char* kStyle = R"css(
body{font-family:sans-serif;margin:1.5em 2em;max-width:1000px;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em}
table.summary{border-collapse:collapse;font-size:14px}
table.summary td,table.summary th{border:1px solid #ccc;padding:3px 9px;text-align:left;vertical-align:top}
table.summary th{background:#f3f3f3;font-weight:600;white-space:nowrap}
.warning{background:#fff0d0;border:1px solid #e0a000;padding:.6em 1em}
.note{color:#666}
svg.plot{display:block;margin:.4em 0;max-width:100%;height:auto}
svg.plot .title{font-size:13px;font-weight:600;fill:#222}
svg.plot .tick{font-size:11px;fill:#555}
svg.plot .frame{fill:none;stroke:#999}
svg.plot .grid{stroke:#e4e4e4}
#map-box{position:relative;border:1px solid #aaa;width:960px;max-width:100%}
#map{display:block;cursor:grab;background:#ddd;max-width:100%}
#map-tip{position:absolute;pointer-events:none;background:rgba(255,255,255,.95);border:1px solid #888;
 padding:4px 7px;font-size:12px;white-space:pre;display:none}
.legend span{display:inline-block;margin-right:1.2em;font-size:13px}
.legend i{display:inline-block;width:18px;height:4px;margin-right:5px;vertical-align:middle}
pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:12px}
)css";

constexpr const char* kMapScript = R"js(
(() => {
  'use strict';
  const data = JSON.parse(document.getElementById('a1slam-data').textContent);
  const canvas = document.getElementById('map');
  const tip = document.getElementById('map-tip');
  const ctx = canvas.getContext('2d', {willReadFrequently: location.hash === '#selftest'});
  const image = document.getElementById('map-image');
  const scans = data.scans, n = scans.t.length;
  const view = {scale: 1, x0: 0, y0: 0};  // screen = ((x - x0) * scale, (y0 - y) * scale)
  let picked = -1, pinned = false, drag = null;

  const screen = (x, y) => [(x - view.x0) * view.scale, (view.y0 - y) * view.scale];
  const world = (sx, sy) => [view.x0 + sx / view.scale, view.y0 - sy / view.scale];

  function bounds() {
    const b = {x0: Infinity, y0: Infinity, x1: -Infinity, y1: -Infinity};
    const add = (x, y) => {
      b.x0 = Math.min(b.x0, x); b.x1 = Math.max(b.x1, x);
      b.y0 = Math.min(b.y0, y); b.y1 = Math.max(b.y1, y);
    };
    for (let i = 0; i < n; ++i) add(scans.x[i], scans.y[i]);
    for (const p of data.truth) add(p[0], p[1]);
    if (data.map) {
      const m = data.map;
      add(m.origin[0], m.origin[1]);
      add(m.origin[0] + m.width * m.resolution, m.origin[1] + m.height * m.resolution);
    }
    if (!(b.x0 <= b.x1)) return {x0: -1, y0: -1, x1: 1, y1: 1};
    return b;
  }

  function fit() {
    const b = bounds();
    const w = Math.max(b.x1 - b.x0, 0.5), h = Math.max(b.y1 - b.y0, 0.5);
    view.scale = 0.95 * Math.min(canvas.width / w, canvas.height / h);
    view.x0 = (b.x0 + b.x1) / 2 - canvas.width / 2 / view.scale;
    view.y0 = (b.y0 + b.y1) / 2 + canvas.height / 2 / view.scale;
    draw();
  }

  function colour(i) {
    const f = scans.flags ? scans.flags[i] || 0 : 0;
    if (f & 4) return '#d01010';
    if (f & 2) return '#e08000';
    return '#1a5ae0';
  }

  function draw() {
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#d8d8d8';
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (data.map && image) {
      const m = data.map;
      const [sx, sy] = screen(m.origin[0], m.origin[1] + m.height * m.resolution);
      ctx.imageSmoothingEnabled = view.scale * m.resolution < 1;
      ctx.drawImage(image, sx, sy, m.width * m.resolution * view.scale,
                    m.height * m.resolution * view.scale);
    }
    ctx.lineJoin = 'round';
    if (data.truth.length > 1) {
      ctx.strokeStyle = 'rgba(0,170,190,0.7)';
      ctx.lineWidth = 4;
      ctx.beginPath();
      data.truth.forEach((p, i) => {
        const [sx, sy] = screen(p[0], p[1]);
        if (i === 0) ctx.moveTo(sx, sy); else ctx.lineTo(sx, sy);
      });
      ctx.stroke();
    }
    ctx.lineWidth = 1.6;
    for (const c of ['#1a5ae0', '#e08000', '#d01010']) {  // one path per colour
      ctx.strokeStyle = c;
      ctx.beginPath();
      for (let i = 1; i < n; ++i) {
        if (colour(i) !== c) continue;
        const [ax, ay] = screen(scans.x[i - 1], scans.y[i - 1]);
        const [bx, by] = screen(scans.x[i], scans.y[i]);
        ctx.moveTo(ax, ay);
        ctx.lineTo(bx, by);
      }
      ctx.stroke();
    }
    ctx.strokeStyle = '#10a030';
    ctx.lineWidth = 1.2;
    for (const l of data.loops) {
      const [ax, ay] = screen(l[0], l[1]);
      const [bx, by] = screen(l[2], l[3]);
      ctx.beginPath();
      ctx.moveTo(ax, ay);
      ctx.lineTo(bx, by);
      ctx.stroke();
    }
    if (picked >= 0) {
      const [sx, sy] = screen(scans.x[picked], scans.y[picked]);
      ctx.strokeStyle = '#000';
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.arc(sx, sy, 6, 0, 2 * Math.PI);
      ctx.stroke();
    }
  }

  function zoom(factor, sx = canvas.width / 2, sy = canvas.height / 2) {
    const [wx, wy] = world(sx, sy);
    view.scale = Math.min(Math.max(view.scale * factor, 1e-3), 1e5);
    view.x0 = wx - sx / view.scale;
    view.y0 = wy + sy / view.scale;
    draw();
  }

  function pan(dx, dy) {
    view.x0 -= dx / view.scale;
    view.y0 += dy / view.scale;
    draw();
  }

  // The scan nearest to a screen point, within `radius` pixels; -1 when none is.
  function nearest(sx, sy, radius) {
    let best = -1, best_d = radius * radius;
    for (let i = 0; i < n; ++i) {
      const [px, py] = screen(scans.x[i], scans.y[i]);
      const d = (px - sx) * (px - sx) + (py - sy) * (py - sy);
      if (d <= best_d) { best = i; best_d = d; }
    }
    return best;
  }

  function describe(i) {
    let s = `scan ${i}, t = ${scans.t[i].toFixed(3)} s ` +
            `(${(scans.t[i] - scans.t[0]).toFixed(1)} s into the run)\n` +
            `at (${scans.x[i].toFixed(2)}, ${scans.y[i].toFixed(2)}) m`;
    if (!scans.flags || scans.flags.length <= i) return s;
    const f = scans.flags[i];
    s += `\nwindow anchored by ${data.anchors[scans.anchor[i]]}`;
    s += `\n${scans.factors[i]} of ${scans.registrations[i]} registrations made skip factors`;
    if (f & 1) s += '\nkeyframe';
    if (f & 2) s += '\nheld by the motion model alone';
    if (f & 4) s += '\nplaced by a recovery';
    if (f & 8) s += '\nclosed a loop';
    return s;
  }

  function show(i, sx, sy) {
    picked = i;
    draw();
    if (i < 0) { tip.style.display = 'none'; return; }
    tip.textContent = describe(i);
    tip.style.left = `${Math.min(sx + 14, canvas.clientWidth - 240)}px`;
    tip.style.top = `${sy + 14}px`;
    tip.style.display = 'block';
  }

  // Mouse positions in canvas pixels (the canvas may be drawn smaller than it is).
  const at = (e) => {
    const r = canvas.getBoundingClientRect();
    return [(e.clientX - r.left) * canvas.width / r.width, (e.clientY - r.top) * canvas.height / r.height];
  };
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const [sx, sy] = at(e);
    zoom(Math.exp(-e.deltaY * 0.0015), sx, sy);
  }, {passive: false});
  canvas.addEventListener('mousedown', (e) => { drag = at(e); canvas.style.cursor = 'grabbing'; });
  window.addEventListener('mouseup', () => { drag = null; canvas.style.cursor = 'grab'; });
  canvas.addEventListener('mousemove', (e) => {
    const [sx, sy] = at(e);
    if (drag) {
      pan(sx - drag[0], sy - drag[1]);
      drag = [sx, sy];
    } else if (!pinned) {
      show(nearest(sx, sy, 8), sx, sy);
    }
  });
  canvas.addEventListener('click', (e) => {
    const [sx, sy] = at(e);
    const i = nearest(sx, sy, 8);
    pinned = i >= 0;
    show(i, sx, sy);
  });
  canvas.addEventListener('dblclick', fit);
  document.getElementById('map-fit').addEventListener('click', fit);
  document.getElementById('map-in').addEventListener('click', () => zoom(1.5));
  document.getElementById('map-out').addEventListener('click', () => zoom(1 / 1.5));

  // For scripts and tests: the view, and the same moves a user makes.
  window.a1slamMap = {
    view: () => ({...view}), zoom, pan, fit, nearest, describe,
    pick: (i) => { const [sx, sy] = screen(scans.x[i], scans.y[i]); show(i, sx, sy); },
  };

  function selftest() {
    const sum = () => {
      const d = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
      let dark = 0, total = 0;
      for (let i = 0; i < d.length; i += 4) {
        total = (total + d[i] * 7 + d[i + 1] * 13 + d[i + 2] * 17 + i) % 1000000007;
        if (d[i] < 60 && d[i + 1] < 60 && d[i + 2] < 60) ++dark;
      }
      return {hash: total, dark};
    };
    const before = {view: window.a1slamMap.view(), pixels: sum()};
    zoom(2);
    const after = {view: window.a1slamMap.view(), pixels: sum()};
    const result = {before, after, scans: n, loops: data.loops.length,
                    map: !!data.map, described: n > 0 ? describe(0) : '',
                    errors: window.a1slamErrors.slice()};
    fit();
    document.getElementById('selftest').textContent = JSON.stringify(result);
    console.log('a1slam selftest ' + JSON.stringify(result));
  }

  const ready = () => {
    fit();
    if (location.hash === '#selftest') selftest();
    const pick = location.hash.match(/^#scan=(\d+)$/);  // a link to one scan
    if (pick && +pick[1] < n) window.a1slamMap.pick(+pick[1]);
  };
  if (image && !image.complete) image.addEventListener('load', ready); else ready();
})();
)js";

std::string map_html(const RunFiles& run, const std::optional<Truth>& truth) {
  const json data = map_data(run, truth);
  std::string html;
  if (!data["map"].is_null()) {
    html += fmt::format("<img id=\"map-image\" alt=\"\" hidden src=\"{}\">\n",
                        data["map"]["png"].get<std::string>());
  }
  json script_data = data;
  if (!script_data["map"].is_null()) script_data["map"].erase("png");  // the <img> holds it
  html += R"(<div id="map-box"><canvas id="map" width="960" height="640"></canvas>)"
          R"(<div id="map-tip"></div></div>
<p class="legend"><button id="map-fit">fit</button> <button id="map-in">+</button>
<button id="map-out">&minus;</button> &nbsp; wheel: zoom, drag: pan, hover or click the
trajectory: a scan's time and registration &nbsp;
<span><i style="background:#1a5ae0"></i>tracked</span><span><i style="background:#e08000"></i>motion model only</span><span><i style="background:#d01010"></i>recovery</span><span><i style="background:#10a030"></i>loop closure</span>)";
  if (truth) html += R"(<span><i style="background:#00aabe"></i>ground truth (aligned)</span>)";
  html += "</p>\n<script type=\"application/json\" id=\"a1slam-data\">" +
          script_safe(script_data.dump()) + "</script>\n";
  return html;
}

std::string links_html(const RunFiles& run) {
  std::vector<std::string> links;
  for (const auto& name : run.present)
    links.push_back(fmt::format("<a href=\"{0}\">{0}</a>", html_escape(name)));
  return fmt::format("<p>Files of this run: {}</p>\n", fmt::join(links, ", "));
}

}  // namespace

std::string format_run_report(const std::filesystem::path& dir, const ReportOptions& options) {
  const RunFiles run = read_run_files(dir);
  Rows rows = summary_rows(run);
  const std::optional<Truth> truth = score_truth(run, options, &rows);
  const std::string title = "a1slam run: " + text(run.stats, {"input"});
  std::string html = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n"
      "<style>{}</style>\n<script>window.a1slamErrors=[];window.addEventListener('error',"
      "(e)=>window.a1slamErrors.push(String(e.message)));</script>\n</head><body>\n<h1>{}</h1>\n",
      html_escape(title), kStyle, html_escape(title));
  if (at(run.stats, {"interrupted"}).is_boolean() && run.stats["interrupted"].get<bool>()) {
    html +=
        "<p class=\"warning\">This run was stopped by a signal before the end of its input: "
        "what follows are the estimates as they were then.</p>\n";
  }
  html += table_html(rows);
  html += "<h2>Map and trajectory</h2>\n" + map_html(run, truth);
  html += "<h2>Over the run</h2>\n" + plots_html(run, truth);
  const std::string config = text(run.stats, {"config"});
  if (!config.empty()) {
    const auto lines = std::count(config.begin(), config.end(), '\n');
    html += fmt::format(
        "<h2>Configuration</h2>\n<details><summary>the settings of this run (YAML, {} lines; "
        "a1slam run -c reads it back)</summary>\n<pre>{}</pre></details>\n",
        lines, html_escape(config));
  }
  html += links_html(run);
  html += "<pre id=\"selftest\" hidden></pre>\n<script>" + std::string(kMapScript) +
          "</script>\n</body></html>\n";
  return html;
}

void write_run_report(const std::filesystem::path& dir, const ReportOptions& options) {
  write_file_atomic(dir / "report.html", format_run_report(dir, options));
}

}  // namespace a1slam::io
