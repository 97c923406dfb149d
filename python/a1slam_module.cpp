// The Python module `a1slam`: the C++ core and readers with numpy arrays in and out. Poses are
// (x, y, θ) tuples or 3×3 matrices; trajectories N×4 arrays (t, x, y, θ). The GIL is released
// while scans are registered and graphs solved; each Pipeline serialises the calls made on it
// from several Python threads. Errors are the CLI's: io::InputError as a1slam.InputError, a
// bad setting as ValueError, with the same messages.
#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <mutex>
#include <type_traits>

#include "a1slam/config.hpp"
#include "a1slam/eval/metrics.hpp"
#include "a1slam/gicp.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/run_outputs.hpp"
#include "a1slam/io/tum.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/sim/simulator.hpp"

namespace py = pybind11;
using namespace a1slam;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// ---- arrays and poses ---------------------------------------------------------------------

py::array_t<double> vector_array(const std::vector<double>& v) {
  return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
}

std::vector<double> vector_of(const DoubleArray& a, const char* name) {
  if (a.ndim() != 1)
    throw py::value_error(fmt::format("{} must be a 1-D array, not {}-D", name, a.ndim()));
  return std::vector<double>(a.data(), a.data() + a.size());
}

std::vector<Eigen::Vector2d> points_of(const DoubleArray& xy, const char* name) {
  if (xy.ndim() != 2 || xy.shape(1) != 2)
    throw py::value_error(fmt::format("{} must be an N×2 array of points", name));
  std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(xy.shape(0)));
  const auto r = xy.unchecked<2>();
  for (py::ssize_t i = 0; i < xy.shape(0); ++i)
    points[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1)};
  return points;
}

py::tuple tuple_of(const SE2& pose) { return py::make_tuple(pose.x(), pose.y(), pose.theta()); }

py::array_t<double> matrix_of(const Eigen::Matrix3d& m) {
  py::array_t<double> out({3, 3});
  auto w = out.mutable_unchecked<2>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) w(i, j) = m(i, j);
  return out;
}

// A pose given as (x, y, θ) or as a 3×3 homogeneous matrix.
SE2 pose_of(const py::handle& value, const char* name) {
  const DoubleArray a = DoubleArray::ensure(value);
  if (!a) throw py::value_error(fmt::format("{} must be (x, y, theta) or a 3×3 matrix", name));
  if (a.ndim() == 1 && a.size() == 3) return SE2(a.at(0), a.at(1), a.at(2));
  if (a.ndim() == 2 && a.shape(0) == 3 && a.shape(1) == 3)
    return SE2(a.at(0, 2), a.at(1, 2), std::atan2(a.at(1, 0), a.at(0, 0)));
  throw py::value_error(fmt::format("{} must be (x, y, theta) or a 3×3 matrix", name));
}

std::optional<SE2> optional_pose(const py::object& value, const char* name) {
  if (value.is_none()) return std::nullopt;
  return pose_of(value, name);
}

py::array_t<double> trajectory_array(const Trajectory& trajectory) {
  py::array_t<double> out({static_cast<py::ssize_t>(trajectory.size()), py::ssize_t{4}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const StampedPose& p = trajectory.poses()[i];
    const auto row = static_cast<py::ssize_t>(i);
    w(row, 0) = p.time;
    w(row, 1) = p.pose.x();
    w(row, 2) = p.pose.y();
    w(row, 3) = p.pose.theta();
  }
  return out;
}

Trajectory trajectory_of(const DoubleArray& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 4)
    throw py::value_error(fmt::format("{} must be an N×4 array (t, x, y, theta)", name));
  Trajectory trajectory;
  const auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    if (!trajectory.empty() && !(r(i, 0) > trajectory.end_time()))
      throw py::value_error(fmt::format("{}: row {} is not after the one before", name, i));
    trajectory.push_back(r(i, 0), SE2(r(i, 1), r(i, 2), r(i, 3)));
  }
  return trajectory;
}

// ---- configuration ------------------------------------------------------------------------

bool has_field(const std::string& name) {
  SlamConfig config;
  bool found = false;
  visit_fields(config, [&](std::string_view n, auto&, std::string_view) { found |= n == name; });
  return found;
}

bool is_section(const std::string& prefix) {
  SlamConfig config;
  bool found = false;
  visit_fields(config, [&](std::string_view n, auto&, std::string_view) {
    found |= n.size() > prefix.size() && n.substr(0, prefix.size() + 1) == prefix + ".";
  });
  return found;
}

py::object field_value(const SlamConfig& config, const std::string& name) {
  py::object out = py::none();
  SlamConfig copy = config;
  visit_fields(copy, [&](std::string_view n, auto& field, std::string_view) {
    if (n != name) return;
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_enum_v<T>)
      out = py::str(to_string(field));
    else
      out = py::cast(field);
  });
  return out;
}

// Sets a field as `--set name=value` would, so a bad value gets the CLI's message.
void set_field(SlamConfig* config, const std::string& name, const py::handle& value) {
  std::string text;
  if (py::isinstance<py::bool_>(value))
    text = value.cast<bool>() ? "true" : "false";
  else if (py::isinstance<py::float_>(value))
    text = fmt::format("{}", value.cast<double>());
  else
    text = py::str(value).cast<std::string>();
  io::set_config_value(name + "=" + text, config);
}

struct ConfigSection {
  py::object config;  // the a1slam.Config it belongs to, kept alive
  std::string prefix;
};

SlamConfig& config_of(const py::object& config) { return config.cast<SlamConfig&>(); }

py::object config_attribute(const py::object& config, const std::string& name) {
  if (has_field(name)) return field_value(config_of(config), name);
  if (is_section(name)) return py::cast(ConfigSection{config, name});
  throw py::attribute_error(fmt::format("a1slam.Config has no setting or section '{}'", name));
}

// ---- scans --------------------------------------------------------------------------------

Scan make_scan(const DoubleArray& ranges, double time, const py::object& angles, double angle_min,
               double angle_increment, double range_min, double range_max, double scan_time,
               double time_increment) {
  ScanMetadata m;
  m.angle_min = angle_min;
  m.angle_increment = angle_increment;
  m.range_min = range_min;
  m.range_max = range_max;
  m.scan_time = scan_time;
  m.time_increment = time_increment;
  Scan scan = Scan::uniform(time, m, vector_of(ranges, "ranges"));
  if (!angles.is_none()) {
    scan.angles = vector_of(DoubleArray::ensure(angles), "angles");
    if (scan.angles.size() != scan.ranges.size())
      throw py::value_error(
          fmt::format("{} angles for {} ranges", scan.angles.size(), scan.ranges.size()));
    if (scan.ranges.size() > 1) {
      scan.metadata.angle_min = scan.angles.front();
      scan.metadata.angle_increment =
          (scan.angles.back() - scan.angles.front()) / static_cast<double>(scan.ranges.size() - 1);
    }
  } else if (!(angle_increment != 0.0) && scan.ranges.size() > 1) {
    throw py::value_error("give angles, or angle_min and angle_increment");
  }
  return scan;
}

// ---- the pipeline -------------------------------------------------------------------------

class PyPipeline {
 public:
  explicit PyPipeline(const SlamConfig& config) : pipeline_(config) {}

  ScanResult add_scan(const Scan& scan, const py::object& odometry) {
    const std::optional<SE2> odom = optional_pose(odometry, "odometry");
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    return pipeline_.add_scan(scan, odom);
  }
  void add_imu(double time, double yaw_rate) {
    const std::lock_guard<std::mutex> lock(mutex_);
    pipeline_.add_imu(time, yaw_rate);
  }
  SolveReport optimize_all() {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(mutex_);
    return pipeline_.optimize_all();
  }
  py::array_t<double> trajectory() {
    Trajectory t;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      t = pipeline_.trajectory();
    }
    return trajectory_array(t);
  }
  py::array_t<double> online_trajectory() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return trajectory_array(pipeline_.online_trajectory());
  }
  py::dict map() {
    OccupancyGrid grid;
    {
      py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      grid = build_grid(pipeline_.map_keyframes(), pipeline_.config().map);
    }
    // Rows from the grid's lower edge (y = origin y) up: occupancy[iy, ix], as map_server's
    // ROS message holds it (-1 unknown, 0 free, 100 occupied).
    py::array_t<std::int8_t> occupancy({grid.height(), grid.width()});
    auto w = occupancy.mutable_unchecked<2>();
    for (int iy = 0; iy < grid.height(); ++iy)
      for (int ix = 0; ix < grid.width(); ++ix) {
        const auto cell = grid.state(ix, iy);
        w(iy, ix) = cell == OccupancyGrid::Cell::unknown ? -1
                    : cell == OccupancyGrid::Cell::free  ? 0
                                                         : 100;
      }
    py::dict out;
    out["occupancy"] = occupancy;
    out["origin"] = py::make_tuple(grid.origin().x(), grid.origin().y());
    out["resolution"] = grid.settings().resolution;
    return out;
  }
  py::object stats() {
    std::string json;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      json = io::format_stats_json(pipeline_, io::RunInfo{});
    }
    return py::module_::import("json").attr("loads")(json);
  }
  SlamConfig config() const { return pipeline_.config(); }

 private:
  std::mutex mutex_;
  Pipeline pipeline_;
};

// ---- registration -------------------------------------------------------------------------

RegistrationResult register_points(const DoubleArray& source_xy, const DoubleArray& target_xy,
                                   const py::object& initial, const py::kwargs& settings) {
  SlamConfig config;
  for (const auto& [key, value] : settings) {
    const std::string name = key.cast<std::string>();
    set_field(&config, name.find('.') == std::string::npos ? "gicp." + name : name, value);
  }
  const SE2 guess = initial.is_none() ? SE2() : pose_of(initial, "initial");
  const std::vector<Eigen::Vector2d> source = points_of(source_xy, "source_xy"),
                                     target = points_of(target_xy, "target_xy");
  py::gil_scoped_release release;
  // Each cloud is a sweep seen from its own frame's origin.
  const PreparedScan s =
      prepare_submap({SubmapSweep{Eigen::Vector2d::Zero(), source}}, config.preprocess);
  const PreparedScan t =
      prepare_submap({SubmapSweep{Eigen::Vector2d::Zero(), target}}, config.preprocess);
  return register_scans(t, s, guess, config.gicp);
}

// ---- readers ------------------------------------------------------------------------------

struct Imu {
  double time = 0.0;
  double yaw_rate = 0.0;
};

class PyLogReader {
 public:
  PyLogReader(const std::string& path, bool with_imu, const io::LogOptions& options)
      : reader_(path, options), with_imu_(with_imu) {}
  py::object next() {
    while (true) {
      std::optional<io::LogRecord> record;
      {
        py::gil_scoped_release release;
        record = reader_.next();
      }
      if (!record) throw py::stop_iteration();
      if (auto* scan = std::get_if<io::LogScan>(&*record)) return py::cast(std::move(*scan));
      if (with_imu_) {
        const auto& imu = std::get<io::LogImu>(*record);
        return py::cast(Imu{imu.time, imu.yaw_rate});
      }
    }
  }
  std::string summary() const { return reader_.summary(); }

 private:
  io::LogReader reader_;
  bool with_imu_;
};

py::dict stats_dict(const eval::ErrorStats& s) {
  py::dict d;
  d["count"] = s.count;
  d["rmse"] = s.rmse;
  d["mean"] = s.mean;
  d["median"] = s.median;
  d["std"] = s.std;
  d["min"] = s.min;
  d["max"] = s.max;
  return d;
}

struct Simulation {
  std::vector<Scan> scans;
  Trajectory ground_truth, odometry;
  std::vector<sim::ImuSample> imu;
};

}  // namespace

PYBIND11_MODULE(a1slam, m) {
  m.doc() = "a1slam: 2D LiDAR SLAM (sliding-window GICP, pose graph, loop closure) from Python";
  py::register_exception<io::InputError>(m, "InputError", PyExc_ValueError);

  py::class_<SlamConfig>(m, "Config",
                         "Every setting of `a1slam run --dump-config`, as attributes "
                         "(config.window.size) or by name (config['window.size']).")
      .def(py::init<>())
      .def_static(
          "from_yaml",
          [](const std::string& text) {
            SlamConfig c;
            io::apply_config_yaml(text, "<yaml>", &c);
            c.validate();
            return c;
          },
          py::arg("text"), "A config from YAML text (the defaults where it says nothing).")
      .def_static(
          "load",
          [](const std::string& path) {
            SlamConfig c;
            io::load_config(path, &c);
            return c;
          },
          py::arg("path"), "A config from a YAML file, as `a1slam run -c FILE` reads it.")
      .def(
          "to_yaml", [](const SlamConfig& c) { return io::dump_config(c); },
          "Every setting with its value and documentation, as YAML.")
      .def("validate", &SlamConfig::validate, "ValueError naming the first bad setting.")
      .def_static("keys",
                  [] {
                    std::vector<std::string> names;
                    SlamConfig c;
                    visit_fields(c, [&](std::string_view n, auto&, std::string_view) {
                      names.emplace_back(n);
                    });
                    return names;
                  })
      .def("__getitem__",
           [](const SlamConfig& c, const std::string& name) {
             if (!has_field(name)) throw py::key_error(name);
             return field_value(c, name);
           })
      .def("__setitem__", [](SlamConfig& c, const std::string& name,
                             const py::object& value) { set_field(&c, name, value); })
      .def("__getattr__", [](const py::object& self,
                             const std::string& name) { return config_attribute(self, name); })
      .def("__setattr__", [](SlamConfig& c, const std::string& name, const py::object& value) {
        set_field(&c, name, value);
      });

  py::class_<ConfigSection>(m, "ConfigSection")
      .def("__getattr__",
           [](const ConfigSection& s, const std::string& name) {
             return config_attribute(s.config, s.prefix + "." + name);
           })
      .def("__setattr__",
           [](const ConfigSection& s, const std::string& name, const py::object& value) {
             set_field(&config_of(s.config), s.prefix + "." + name, value);
           })
      .def("__repr__",
           [](const ConfigSection& s) { return "<a1slam.Config section " + s.prefix + ">"; });

  py::class_<Scan>(m, "Scan", "One 2D laser scan: ranges with their angles and beam times.")
      .def(py::init(&make_scan), py::arg("ranges"), py::arg("time"), py::arg("angles") = py::none(),
           py::arg("angle_min") = 0.0, py::arg("angle_increment") = 0.0, py::arg("range_min") = 0.0,
           py::arg("range_max") = 0.0, py::arg("scan_time") = 0.0, py::arg("time_increment") = 0.0)
      .def_readonly("time", &Scan::timestamp)
      .def_property_readonly("ranges", [](const Scan& s) { return vector_array(s.ranges); })
      .def_property_readonly("angles", [](const Scan& s) { return vector_array(s.angles); })
      .def_property_readonly("relative_times",
                             [](const Scan& s) { return vector_array(s.relative_times); })
      .def_property_readonly("intensities",
                             [](const Scan& s) { return vector_array(s.intensities); })
      .def_property_readonly("range_min", [](const Scan& s) { return s.metadata.range_min; })
      .def_property_readonly("range_max", [](const Scan& s) { return s.metadata.range_max; })
      .def("__len__", &Scan::size);

  py::class_<io::LogScan>(m, "LogScan", "A scan read from a log, with what the log gave with it.")
      .def_readonly("scan", &io::LogScan::scan)
      .def_property_readonly("odometry",
                             [](const io::LogScan& s) -> py::object {
                               return s.odometry ? py::object(tuple_of(*s.odometry)) : py::none();
                             })
      .def_property_readonly("pose",
                             [](const io::LogScan& s) -> py::object {
                               return s.pose ? py::object(tuple_of(*s.pose)) : py::none();
                             })
      .def_readonly("where", &io::LogScan::where);

  py::class_<Imu>(m, "Imu", "A gyro sample from a bag.")
      .def_readonly("time", &Imu::time)
      .def_readonly("yaw_rate", &Imu::yaw_rate);

  py::class_<PyLogReader>(m, "LogReader",
                          "Scans of a CARMEN log, a ROS1 bag or a ROS 2 bag, in file order (as "
                          "`a1slam run` reads them); with with_imu, the bags' gyro samples too.")
      .def(py::init([](const std::string& path, bool with_imu, const std::string& scan_topic,
                       const std::string& imu_topic, const std::string& odom_topic,
                       double sweep_time, const std::string& timestamps, double rate, bool strict) {
             io::LogOptions o;
             o.topics = {scan_topic, imu_topic, odom_topic};
             o.sweep_time = sweep_time;
             o.timestamps = io::timestamp_mode_from_string(timestamps);
             o.rate = rate;
             o.strict = strict;
             return std::make_unique<PyLogReader>(path, with_imu, o);
           }),
           py::arg("path"), py::arg("with_imu") = false, py::arg("scan_topic") = "",
           py::arg("imu_topic") = "", py::arg("odom_topic") = "", py::arg("sweep_time") = 0.0,
           py::arg("timestamps") = "auto", py::arg("rate") = 10.0, py::arg("strict") = false)
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", &PyLogReader::next)
      .def_property_readonly("summary", &PyLogReader::summary);

  py::class_<ScanResult>(m, "ScanResult", "What became of one scan.")
      .def_readonly("accepted", &ScanResult::accepted)
      .def_property_readonly(
          "rejection", [](const ScanResult& r) { return std::string(to_string(r.rejection)); })
      .def_readonly("rejection_detail", &ScanResult::rejection_detail)
      .def_readonly("index", &ScanResult::pose)
      .def_readonly("time", &ScanResult::timestamp)
      .def_property_readonly("pose", [](const ScanResult& r) { return tuple_of(r.T_world_scan); })
      .def_property_readonly("pose_matrix",
                             [](const ScanResult& r) { return matrix_of(r.T_world_scan.matrix()); })
      .def_property_readonly("covariance",
                             [](const ScanResult& r) { return matrix_of(r.covariance); })
      .def_readonly("keyframe", &ScanResult::keyframe)
      .def_readonly("motion_only", &ScanResult::motion_only)
      .def_readonly("loop_closures", &ScanResult::loop_closures)
      .def_readonly("corrected", &ScanResult::corrected)
      .def_property_readonly("factors", [](const ScanResult& r) { return r.registrations.factors; })
      .def_property_readonly("seconds", [](const ScanResult& r) { return r.timings.total * 1e-6; });

  py::class_<SolveReport>(m, "SolveReport")
      .def_readonly("iterations", &SolveReport::iterations)
      .def_readonly("converged", &SolveReport::converged)
      .def_readonly("initial_cost", &SolveReport::initial_cost)
      .def_readonly("final_cost", &SolveReport::final_cost);

  py::class_<PyPipeline>(m, "Pipeline",
                         "The SLAM system: scans (and odometry, gyro) in, poses out; the same "
                         "object `a1slam run` drives.")
      .def(py::init<const SlamConfig&>(), py::arg("config") = SlamConfig{})
      .def("add_scan", &PyPipeline::add_scan, py::arg("scan"), py::arg("odometry") = py::none(),
           "Processes one scan; odometry is its (x, y, theta) pose in any fixed frame.")
      .def(
          "add_scan",
          [](PyPipeline& p, const DoubleArray& ranges, double time, const py::object& angles,
             double angle_min, double angle_increment, double range_min, double range_max,
             double scan_time, double time_increment, const py::object& odometry) {
            return p.add_scan(make_scan(ranges, time, angles, angle_min, angle_increment, range_min,
                                        range_max, scan_time, time_increment),
                              odometry);
          },
          py::arg("ranges"), py::arg("time"), py::arg("angles") = py::none(),
          py::arg("angle_min") = 0.0, py::arg("angle_increment") = 0.0, py::arg("range_min") = 0.0,
          py::arg("range_max") = 0.0, py::arg("scan_time") = 0.0, py::arg("time_increment") = 0.0,
          py::arg("odometry") = py::none())
      .def("add_imu", &PyPipeline::add_imu, py::arg("time"), py::arg("yaw_rate"))
      .def("optimize_all", &PyPipeline::optimize_all,
           "Re-solves the whole graph (as the end of `a1slam run` does).")
      .def("trajectory", &PyPipeline::trajectory, "Current estimates: N×4 (t, x, y, theta).")
      .def("online_trajectory", &PyPipeline::online_trajectory,
           "Each pose as it was right after its scan: N×4.")
      .def("map", &PyPipeline::map,
           "The occupancy grid of the keyframes: {'occupancy': int8 [rows y, cols x] (-1, 0, "
           "100), 'origin': (x, y) of cell [0, 0]'s corner, 'resolution': m}.")
      .def("stats", &PyPipeline::stats, "The run's statistics, as in stats.json.")
      .def_property_readonly("config", &PyPipeline::config);

  py::class_<RegistrationResult>(m, "RegistrationResult")
      .def_property_readonly(
          "pose", [](const RegistrationResult& r) { return tuple_of(r.T_target_source); })
      .def_property_readonly(
          "matrix",
          [](const RegistrationResult& r) { return matrix_of(r.T_target_source.matrix()); })
      .def_property_readonly("information",
                             [](const RegistrationResult& r) { return matrix_of(r.information); })
      .def_readonly("fitness", &RegistrationResult::fitness)
      .def_readonly("inliers", &RegistrationResult::inliers)
      .def_readonly("inlier_ratio", &RegistrationResult::inlier_ratio)
      .def_readonly("iterations", &RegistrationResult::iterations)
      .def_readonly("converged", &RegistrationResult::converged)
      .def_property_readonly("status",
                             [](const RegistrationResult& r) { return to_string(r.status); })
      .def("ok", &RegistrationResult::ok);

  m.def("register", &register_points, py::arg("source_xy"), py::arg("target_xy"),
        py::arg("initial") = py::none(),
        "GICP of N×2 source points onto M×2 target points from `initial` (x, y, theta) or a "
        "3×3 matrix; keyword settings are gicp.* fields (max_correspondence_distance=0.3), or "
        "full names ('preprocess.voxel_size').");

  m.def(
      "read_tum", [](const std::string& path) { return trajectory_array(io::read_tum(path)); },
      py::arg("path"), "A TUM file as N×4 (t, x, y, theta).");
  m.def(
      "write_tum",
      [](const std::string& path, const DoubleArray& trajectory) {
        io::write_tum(path, trajectory_of(trajectory, "trajectory"));
      },
      py::arg("path"), py::arg("trajectory"), "Writes N×4 (t, x, y, theta) as `a1slam run` does.");

  py::class_<Simulation>(m, "Simulation")
      .def_readonly("scans", &Simulation::scans)
      .def_property_readonly("ground_truth",
                             [](const Simulation& s) { return trajectory_array(s.ground_truth); })
      .def_property_readonly("odometry",
                             [](const Simulation& s) { return trajectory_array(s.odometry); })
      .def_property_readonly("imu", [](const Simulation& s) {
        py::array_t<double> out({static_cast<py::ssize_t>(s.imu.size()), py::ssize_t{2}});
        auto w = out.mutable_unchecked<2>();
        for (std::size_t i = 0; i < s.imu.size(); ++i) {
          w(static_cast<py::ssize_t>(i), 0) = s.imu[i].time;
          w(static_cast<py::ssize_t>(i), 1) = s.imu[i].yaw_rate;
        }
        return out;
      });
  m.def(
      "simulate",
      [](const std::string& preset, bool hard, bool aggressive, const py::object& duration,
         const py::object& seed) {
        sim::SimulationSettings s = sim::preset(preset, hard, aggressive);
        if (!duration.is_none()) s.path.duration = duration.cast<double>();
        if (!seed.is_none()) s.seed = seed.cast<std::uint64_t>();
        sim::SimulatedRun run;
        {
          py::gil_scoped_release release;
          run = sim::simulate(s);
        }
        return Simulation{std::move(run.scans), std::move(run.ground_truth),
                          std::move(run.odometry), std::move(run.imu)};
      },
      py::arg("preset") = "a1_1", py::arg("hard") = false, py::arg("aggressive") = false,
      py::arg("duration") = py::none(), py::arg("seed") = py::none(),
      "A simulated run (as `a1slam simulate`): scans, ground truth, odometry, gyro.");

  py::module_ ev = m.def_submodule("eval", "Trajectory errors, evo's definitions.");
  ev.def(
      "ape",
      [](const DoubleArray& reference, const DoubleArray& estimate, double max_dt,
         const std::string& align) {
        const auto r =
            eval::ape(trajectory_of(reference, "reference"), trajectory_of(estimate, "estimate"),
                      max_dt, eval::alignment_named(align));
        py::dict d;
        d["translation"] = stats_dict(r.translation);
        d["rotation"] = stats_dict(r.rotation);
        d["alignment"] = tuple_of(r.alignment);
        d["scale"] = r.scale;
        return d;
      },
      py::arg("reference"), py::arg("estimate"), py::arg("max_dt") = 0.01, py::arg("align") = "se2",
      "Absolute pose error (m, deg) after alignment: align 'se2', 'sim2' (with a scale, "
      "returned as 'scale') or 'none'.");
  ev.def(
      "rpe",
      [](const DoubleArray& reference, const DoubleArray& estimate, double delta,
         const std::string& unit, double max_dt) {
        if (unit != "frames" && unit != "m") throw py::value_error("unit is 'frames' or 'm'");
        const auto r = eval::rpe(
            trajectory_of(reference, "reference"), trajectory_of(estimate, "estimate"), delta,
            unit == "m" ? eval::DeltaUnit::meters : eval::DeltaUnit::frames, max_dt);
        py::dict d;
        d["translation"] = stats_dict(r.translation);
        d["rotation"] = stats_dict(r.rotation);
        return d;
      },
      py::arg("reference"), py::arg("estimate"), py::arg("delta") = 1.0, py::arg("unit") = "frames",
      py::arg("max_dt") = 0.01, "Relative pose error over delta.");
  ev.def(
      "tracking",
      [](const DoubleArray& reference, const DoubleArray& estimate, double max_translation,
         double max_rotation_deg, double max_dt) {
        const auto r = eval::tracking(trajectory_of(reference, "reference"),
                                      trajectory_of(estimate, "estimate"), max_translation,
                                      max_rotation_deg, max_dt);
        py::dict d;
        d["pairs"] = r.pairs;
        d["bad"] = r.bad;
        d["bad_share"] = r.bad_share;
        py::dict faults;
        for (const auto& [fault, count] : r.faults.counted())
          faults[eval::to_string(fault)] = count;
        d["faults"] = faults;
        return d;
      },
      py::arg("reference"), py::arg("estimate"), py::arg("max_translation") = 0.1,
      py::arg("max_rotation_deg") = 2.0, py::arg("max_dt") = 0.01,
      "Share of consecutive pose pairs whose motion is wrong (bad, bad_share, pairs), and the bad "
      "ones by fault: faults = {turn, short, long, sideways}.");
}
