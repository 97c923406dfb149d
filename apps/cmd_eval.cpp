// a1slam eval ape|rpe|relations|tracking|consistency: trajectory errors, evo's definitions, and
// the map consistency of a trajectory with its scans.
#include <fmt/core.h>

#include <nlohmann/json.hpp>

#include "a1slam/eval/consistency.hpp"
#include "a1slam/eval/metrics.hpp"
#include "a1slam/eval/places.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/map_files.hpp"
#include "a1slam/io/sim_files.hpp"
#include "commands.hpp"

namespace a1slam::app {

namespace {

struct EvalOptions {
  std::string reference, estimate;
  double max_dt = 0.01;
  std::string align = "se2";
  double delta = 1.0;
  std::string unit = "frames";
  bool json = false;
  std::string plot;               // directory for pictures
  double max_translation = 0.1;   // m, tracking bound
  double max_rotation_deg = 2.0;  // deg, tracking bound
  double rate = 10.0;             // Hz, CARMEN logs timed in scan order
  std::string odometry_topic;     // ROS 2 bags: the Odometry topic read as a trajectory
  eval::ConsistencySettings consistency;
  std::string config_file;               // places: the loop.* settings that describe places
  std::vector<std::string> assignments;  // places: --set
  eval::PlaceRecallSettings places;
};

// A trajectory argument: TUM file, CARMEN log or ROS 2 bag.
Trajectory trajectory_of(const std::string& path, const EvalOptions& o) {
  return io::read_trajectory(path, o.rate, o.odometry_topic);
}

nlohmann::json to_json(const eval::ErrorStats& s) {
  return {{"count", s.count}, {"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median},
          {"std", s.std},     {"min", s.min},   {"max", s.max}};
}

void print_stats(const char* what, const char* unit, const eval::ErrorStats& s,
                 const char* counted = "poses") {
  fmt::print(
      "{:<12} rmse {:.4f} {}  mean {:.4f}  median {:.4f}  std {:.4f}  min {:.4f}  max {:.4f}  ({} "
      "{})\n",
      what, s.rmse, unit, s.mean, s.median, s.std, s.min, s.max, s.count, counted);
}

// Trajectories overlaid (estimate aligned onto the reference) and the error over time.
void write_ape_plots(const std::string& dir, const Trajectory& reference,
                     const Trajectory& estimate, const eval::ApeResult& result) {
  Trajectory aligned;
  for (const auto& p : estimate.poses()) aligned.push_back(p.time, result.aligned(p.pose));
  std::filesystem::create_directories(dir);
  io::write_trajectory_plot(
      std::filesystem::path(dir) / "trajectories.png",
      {{reference, {0.95, 0.55, 0.1}, "reference", 3.0}, {aligned, {0.1, 0.35, 0.95}, "estimate"}},
      "Trajectories (estimate aligned)");
  io::write_error_plot(std::filesystem::path(dir) / "ape_over_time.png", result.times,
                       result.translation_errors,
                       fmt::format("APE over time, rmse {:.4f} m", result.translation.rmse));
}

int run_ape(const EvalOptions& o) {
  const eval::Alignment alignment = eval::alignment_named(o.align);  // before reading the files
  const Trajectory reference = trajectory_of(o.reference, o),
                   estimate = trajectory_of(o.estimate, o);
  const auto result = eval::ape(reference, estimate, o.max_dt, alignment);
  if (!o.plot.empty()) write_ape_plots(o.plot, reference, estimate, result);
  if (o.json) {
    fmt::print("{}\n", nlohmann::json{{"metric", "ape"},
                                      {"alignment", o.align},
                                      {"scale", result.scale},
                                      {"translation_m", to_json(result.translation)},
                                      {"rotation_deg", to_json(result.rotation)}}
                           .dump(2));
  } else {
    if (o.align == "sim2") {
      fmt::print("APE (alignment: sim2, the estimate scaled by {:.5f})\n", result.scale);
    } else {
      fmt::print("APE (alignment: {})\n", o.align);
    }
    print_stats("translation", "m", result.translation);
    print_stats("rotation", "deg", result.rotation);
  }
  return 0;
}

int run_rpe(const EvalOptions& o) {
  if (o.unit != "frames" && o.unit != "m") throw std::invalid_argument("--unit is frames or m");
  const auto result =
      eval::rpe(trajectory_of(o.reference, o), trajectory_of(o.estimate, o), o.delta,
                o.unit == "m" ? eval::DeltaUnit::meters : eval::DeltaUnit::frames, o.max_dt);
  if (o.json) {
    fmt::print("{}\n", nlohmann::json{{"metric", "rpe"},
                                      {"delta", o.delta},
                                      {"unit", o.unit},
                                      {"translation_m", to_json(result.translation)},
                                      {"rotation_deg", to_json(result.rotation)}}
                           .dump(2));
  } else {
    fmt::print("RPE (delta {} {})\n", o.delta, o.unit);
    print_stats("translation", "m", result.translation);
    print_stats("rotation", "deg", result.rotation);
  }
  return 0;
}

int run_relations(const EvalOptions& o) {
  const auto r =
      eval::relations(io::read_relations(o.reference), trajectory_of(o.estimate, o), o.max_dt);
  if (r.used == 0) throw std::invalid_argument("no relation has estimate poses within --max-dt");
  if (o.json) {
    fmt::print("{}\n", nlohmann::json{{"metric", "relations"},
                                      {"used", r.used},
                                      {"missing", r.missing},
                                      {"translation_mean_m", r.translation_mean},
                                      {"translation_std_m", r.translation_std},
                                      {"translation_sq_mean_m2", r.translation_sq_mean},
                                      {"translation_sq_std_m2", r.translation_sq_std},
                                      {"rotation_mean_deg", r.rotation_mean},
                                      {"rotation_std_deg", r.rotation_std},
                                      {"rotation_sq_mean_deg2", r.rotation_sq_mean},
                                      {"rotation_sq_std_deg2", r.rotation_sq_std}}
                           .dump(2));
  } else {
    fmt::print("relations: {} used, {} without estimate poses\n", r.used, r.missing);
    fmt::print("translation  {:.4f} ± {:.4f} m    squared {:.5f} ± {:.5f} m²\n", r.translation_mean,
               r.translation_std, r.translation_sq_mean, r.translation_sq_std);
    fmt::print("rotation     {:.4f} ± {:.4f} deg  squared {:.5f} ± {:.5f} deg²\n", r.rotation_mean,
               r.rotation_std, r.rotation_sq_mean, r.rotation_sq_std);
  }
  return 0;
}

nlohmann::json faults_json(const eval::TrackingFaults& faults) {
  nlohmann::json json = nlohmann::json::object();
  for (const auto& [fault, count] : faults.counted()) json[eval::to_string(fault)] = count;
  return json;
}

int run_tracking(const EvalOptions& o) {
  const auto r = eval::tracking(trajectory_of(o.reference, o), trajectory_of(o.estimate, o),
                                o.max_translation, o.max_rotation_deg, o.max_dt);
  if (o.json) {
    const auto pair_json = [](const eval::TrackingPair& p) {
      return nlohmann::json{{"t1", p.t1},
                            {"t2", p.t2},
                            {"translation_error_m", p.translation_error},
                            {"rotation_error_deg", p.rotation_error},
                            {"bad", p.bad},
                            {"fault", eval::to_string(p.fault)}};
    };
    nlohmann::json list = nlohmann::json::array();
    for (const auto& p : r.list) list.push_back(pair_json(p));
    fmt::print("{}\n", nlohmann::json{{"metric", "tracking"},
                                      {"max_translation_m", o.max_translation},
                                      {"max_rotation_deg", o.max_rotation_deg},
                                      {"pairs", r.pairs},
                                      {"bad", r.bad},
                                      {"bad_share", r.bad_share},
                                      {"faults", faults_json(r.faults)},
                                      {"worst", pair_json(r.worst)},
                                      {"list", list}}
                           .dump(2));
  } else {
    fmt::print("tracking: {} of {} consecutive pairs bad ({:.1f} %) with bounds {} m, {} deg\n",
               r.bad, r.pairs, 100.0 * r.bad_share, o.max_translation, o.max_rotation_deg);
    fmt::print("bad pairs by fault: {}\n", r.faults.describe());
    fmt::print("worst pair: {:.3f} -> {:.3f} s, {:.3f} m, {:.2f} deg\n", r.worst.t1, r.worst.t2,
               r.worst.translation_error, r.worst.rotation_error);
  }
  return 0;
}

// Every scan of the log as points in its sensor frame, timed as `run` times it.
std::vector<eval::TimedPoints> read_scan_points(const std::string& path, double rate) {
  io::LogOptions options;
  options.rate = rate;
  io::LogReader reader(path, options);
  std::vector<eval::TimedPoints> scans;
  while (auto record = reader.next_scan()) {
    eval::TimedPoints scan = eval::timed_points(record->scan);
    if (!scans.empty() && !(scan.time > scans.back().time)) continue;  // as `run` skips it
    scans.push_back(std::move(scan));
  }
  return scans;
}

int run_consistency(const EvalOptions& o) {
  const std::vector<eval::TimedPoints> scans = read_scan_points(o.reference, o.rate);
  const auto r = eval::consistency(scans, trajectory_of(o.estimate, o), o.consistency);
  const eval::ConsistencySettings& s = o.consistency;
  if (o.json) {
    fmt::print("{}\n", nlohmann::json{{"metric", "consistency"},
                                      {"min_time_apart_s", s.min_time_apart},
                                      {"max_distance_m", s.max_distance},
                                      {"scans", r.scans},
                                      {"scans_without_pose", r.scans_without_pose},
                                      {"points", r.points},
                                      {"with_neighbour", r.with_neighbour},
                                      {"share", r.share},
                                      {"distance_m", to_json(r.distance)}}
                           .dump(2));
  } else {
    fmt::print(
        "consistency: {} of {} points ({:.1f} %) have a point of a scan {} s or more apart "
        "within {} m\n",
        r.with_neighbour, r.points, 100.0 * r.share, s.min_time_apart, s.max_distance);
    print_stats("distance", "m", r.distance, "points");
    if (r.scans_without_pose > 0)
      fmt::print("{} scans without a trajectory pose left out\n", r.scans_without_pose);
  }
  return 0;
}

int run_places(EvalOptions o) {
  SlamConfig config;
  if (!o.config_file.empty()) io::load_config(o.config_file, &config);
  for (const auto& a : o.assignments) io::set_config_value(a, &config);
  config.validate();
  eval::PlaceRecallSettings& s = o.places;
  s.loop = config.loop;
  s.revisit_distance = s.loop.place_linear_window;
  s.candidates = static_cast<std::size_t>(s.loop.alike_places);
  s.max_dt = o.max_dt;
  const auto r =
      eval::place_recall(read_scan_points(o.reference, o.rate), trajectory_of(o.estimate, o), s);
  if (o.json) {
    fmt::print("{}\n", nlohmann::json{{"metric", "places"},
                                      {"revisit_distance_m", s.revisit_distance},
                                      {"max_yaw_error_deg", s.max_yaw_error_deg},
                                      {"candidates", s.candidates},
                                      {"precision", s.precision},
                                      {"places", r.places},
                                      {"queries", r.queries},
                                      {"revisits", r.revisits},
                                      {"best_right", r.best_right},
                                      {"among_right", r.among_right},
                                      {"recall_best", r.recall_best},
                                      {"recall_among", r.recall_among},
                                      {"recall_at_precision", r.recall_at_precision},
                                      {"distance_at_precision", r.distance_at_precision}}
                           .dump(2));
    return 0;
  }
  fmt::print(
      "places: {} kept keyframes described, {} asked for places {} m or more behind, {} of "
      "them revisits (a place within {} m)\n",
      r.places, r.queries, s.loop.min_travel, r.revisits, s.revisit_distance);
  fmt::print(
      "recall: best match right {:.1f} %, one of the first {} right {:.1f} %; at {:.0f} % "
      "precision {:.1f} % (descriptor distance <= {:.3f})\n",
      100.0 * r.recall_best, s.candidates, 100.0 * r.recall_among, 100.0 * s.precision,
      100.0 * r.recall_at_precision, r.distance_at_precision);
  return 0;
}

CLI::App* add_pair(CLI::App* parent, const char* name, const char* help, EvalOptions& o,
                   const char* first) {
  CLI::App* sub = parent->add_subcommand(name, help);
  sub->add_option("reference", o.reference, first)->required();
  sub->add_option("estimate", o.estimate,
                  "Estimated trajectory (TUM, CARMEN log's poses, or a ROS 2 bag's odometry)")
      ->required();
  sub->add_option("--max-dt", o.max_dt, "Largest time difference when associating poses, s")
      ->capture_default_str()
      ->check(number_at_least(0));
  sub->add_option("--rate", o.rate,
                  "CARMEN logs with unusable stamps: the scan rate `run --rate` used (Hz)")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  sub->add_option("--odom-topic", o.odometry_topic,
                  "ROS 2 bags: the nav_msgs/msg/Odometry topic read as a trajectory (default: the "
                  "only one)");
  sub->add_flag("--json", o.json, "Print JSON instead of text");
  return sub;
}

}  // namespace

Command add_eval_command(CLI::App& parent) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* sub = parent.add_subcommand(
      "eval",
      "Trajectory errors: ape, rpe, relations, tracking; map consistency; place recognition");
  sub->require_subcommand(1);
  const char* ref = "Reference trajectory (TUM, a CARMEN log's poses, or a ROS 2 bag's odometry)";
  CLI::App* ape = add_pair(
      sub, "ape", "Absolute pose error after alignment (SE(2), or Sim(2) with a scale)", *o, ref);
  ape->add_option("--align", o->align,
                  "se2 (Umeyama: rotation and translation), sim2 (with a scale too: a map "
                  "uniformly too large or small; the scale is reported) or none")
      ->capture_default_str();
  ape->add_option("--plot", o->plot, "Directory for trajectories.png and ape_over_time.png");
  CLI::App* rpe = add_pair(sub, "rpe", "Relative pose error over a fixed delta", *o, ref);
  rpe->add_option("--delta", o->delta, "Distance between pose pairs")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  rpe->add_option("--unit", o->unit, "frames or m")->capture_default_str();
  add_pair(sub, "relations", "Kümmerle et al. 2009 relation metric", *o,
           "Relation file: t1 t2 x y z roll pitch yaw");
  CLI::App* tracking = add_pair(sub, "tracking",
                                "Share of consecutive pose pairs whose motion is wrong, by fault "
                                "(turn, short, long, sideways)",
                                *o, ref);
  tracking
      ->add_option("--max-translation", o->max_translation,
                   "Bound on a pair's translation error, m")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  tracking
      ->add_option("--max-rotation-deg", o->max_rotation_deg,
                   "Bound on a pair's rotation error, deg")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  CLI::App* consistency = add_pair(
      sub, "consistency",
      "Map consistency: for every scan point, the distance to the nearest point of a scan taken "
      "long before or after, placed by the trajectory",
      *o, "Log with the scans (CARMEN or ROS1 bag)");
  consistency
      ->add_option("--min-time-apart", o->consistency.min_time_apart,
                   "Only points of scans this far apart in time count, s")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  consistency
      ->add_option("--max-distance", o->consistency.max_distance,
                   "Points whose nearest such point is further are left out (seen once), m")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  CLI::App* places =
      add_pair(sub, "places",
               "Place recognition: keyframes kept and described as loop closure does, at the "
               "reference's poses; how often the most alike earlier place is a revisit",
               *o, "Log with the scans (CARMEN or ROS1 bag)");
  places->get_option("estimate")->description("Reference trajectory (TUM, CARMEN log's poses)");
  places->add_option("-c,--config", o->config_file, "YAML config (the loop.* settings apply)");
  places->add_option("--set", o->assignments, "Override one setting, e.g. loop.place_rings=30")
      ->allow_extra_args(false);
  places
      ->add_option("--precision", o->places.precision,
                   "Recall is reported at this precision of the best match")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1.0));
  places
      ->add_option("--max-yaw-error-deg", o->places.max_yaw_error_deg,
                   "A match whose rotation is further from the reference's is wrong, deg")
      ->capture_default_str()
      ->check(number_at_least(0, true));
  return {sub, [o, ape, rpe, tracking, consistency, places] {
            if (places->parsed()) return run_places(*o);
            if (ape->parsed()) return run_ape(*o);
            if (rpe->parsed()) return run_rpe(*o);
            if (tracking->parsed()) return run_tracking(*o);
            if (consistency->parsed()) {
              o->consistency.max_dt = o->max_dt;
              return run_consistency(*o);
            }
            return run_relations(*o);
          }};
}

}  // namespace a1slam::app
