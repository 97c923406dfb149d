"""The Python module against the CLI: the same trajectory bit for bit, the same error messages,
the documented shapes and dtypes, and threads that do not break it. Run by ctest
(Python.Module), with PYTHONPATH at build/python and A1SLAM_CLI naming the a1slam tool."""
import os
import subprocess
import threading

import numpy as np
import pytest

import a1slam

CLI = os.environ.get("A1SLAM_CLI", "a1slam")


def cli(*args):
    return subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """A short simulated run written by `a1slam simulate`, and `a1slam run` on it."""
    d = tmp_path_factory.mktemp("sim")
    assert cli("simulate", "-o", d, "--duration", "8").returncode == 0
    run = cli("run", d / "scans.log", "-o", d / "out", "--set", "global.background=false")
    assert run.returncode == 0, run.stderr
    return d


def run_in_python(log, config=None):
    if config is None:
        config = a1slam.Config()
        config["global.background"] = False
    pipeline = a1slam.Pipeline(config)
    for record in a1slam.LogReader(str(log)):
        pipeline.add_scan(record.scan, record.odometry)
    pipeline.optimize_all()
    return pipeline


def test_the_bindings_reproduce_the_cli_trajectory_bit_for_bit(simulated, tmp_path):
    pipeline = run_in_python(simulated / "scans.log")
    a1slam.write_tum(str(tmp_path / "trajectory.tum"), pipeline.trajectory())
    a1slam.write_tum(str(tmp_path / "online.tum"), pipeline.online_trajectory())
    for name in ("trajectory.tum", "online.tum"):
        assert (tmp_path / name).read_bytes() == (simulated / "out" / name).read_bytes(), name
    assert pipeline.stats()["scans"]["used"] == 80


def test_errors_raise_with_the_cli_messages(tmp_path):
    config = a1slam.Config()
    with pytest.raises(a1slam.InputError) as python_error:
        config.window.sise = 3
    command = cli("run", "--dump-config", "--set", "window.sise=3")
    assert command.returncode != 0
    assert str(python_error.value) in command.stderr
    assert "unknown key 'window.sise'" in str(python_error.value)

    with pytest.raises(a1slam.InputError, match="missing.log: cannot open"):
        a1slam.LogReader(str(tmp_path / "missing.log"))
    (tmp_path / "bad.yaml").write_text("window:\n  size: many\n")
    with pytest.raises(a1slam.InputError, match=r"bad.yaml:2: window.size"):
        a1slam.Config.load(str(tmp_path / "bad.yaml"))
    config = a1slam.Config()
    config.window.size = 0
    with pytest.raises(ValueError, match="window.size"):
        a1slam.Pipeline(config)
    with pytest.raises(AttributeError, match="no setting or section 'nothing'"):
        config.nothing
    with pytest.raises(ValueError, match="N×4"):
        a1slam.eval.ape(np.zeros((3, 3)), np.c_[np.arange(3.0), np.zeros((3, 3))])
    with pytest.raises(ValueError, match="none of se2, sim2, none"):
        a1slam.eval.ape(np.zeros((3, 4)), np.zeros((3, 4)), align="sim3")


def test_arrays_have_the_documented_shapes_and_dtypes():
    sim = a1slam.simulate("a1_2", duration=3)
    assert sim.ground_truth.shape == (len(sim.scans), 4) and sim.ground_truth.dtype == np.float64
    assert sim.imu.shape[1] == 2
    scan = sim.scans[0]
    assert scan.ranges.shape == scan.angles.shape == (len(scan),)
    pipeline = a1slam.Pipeline()
    results = [pipeline.add_scan(s) for s in sim.scans]
    assert all(r.accepted for r in results)
    assert len(results[-1].pose) == 3 and results[-1].pose_matrix.shape == (3, 3)
    assert results[-1].covariance.shape == (3, 3)
    trajectory = pipeline.trajectory()
    assert trajectory.shape == (len(sim.scans), 4) and trajectory.dtype == np.float64
    grid = pipeline.map()
    occupancy = grid["occupancy"]
    assert occupancy.dtype == np.int8 and occupancy.ndim == 2
    assert set(np.unique(occupancy)) <= {-1, 0, 100} and (occupancy == 100).any()
    assert grid["resolution"] == pipeline.config.map.resolution
    ape = a1slam.eval.ape(sim.ground_truth, trajectory)
    assert ape["translation"]["rmse"] < 0.02 and ape["scale"] == 1.0
    scaled = a1slam.eval.ape(sim.ground_truth, trajectory * [1.0, 1.1, 1.1, 1.0], align="sim2")
    assert abs(scaled["scale"] - 1.0 / 1.1) < 0.005
    assert scaled["translation"]["rmse"] < 0.02
    assert a1slam.eval.tracking(sim.ground_truth, sim.ground_truth)["bad"] == 0
    longer = a1slam.eval.tracking(sim.ground_truth, sim.ground_truth * [1.0, 1.1, 1.1, 1.0],
                                  max_translation=1e-4)
    assert longer["bad"] > 0 and longer["faults"]["long"] == longer["bad"]


def test_a_scan_from_arrays_is_the_scan_from_the_log(simulated):
    record = next(iter(a1slam.LogReader(str(simulated / "scans.log"))))
    scan = record.scan
    rebuilt = a1slam.Scan(scan.ranges, scan.time, angles=scan.angles, range_max=scan.range_max)
    assert np.array_equal(rebuilt.angles, scan.angles)
    assert np.array_equal(rebuilt.ranges, scan.ranges)


def test_register_recovers_a_known_transform():
    # The walls of a 6 × 4 m room seen from inside, 2 cm apart.
    t = np.linspace(0.0, 1.0, 300)
    walls = [np.c_[6 * t, 0 * t], np.c_[6 + 0 * t, 4 * t], np.c_[6 * t, 4 + 0 * t], np.c_[0 * t, 4 * t]]
    target = np.vstack(walls) - [3.0, 2.0]
    x, y, theta = 0.12, -0.07, 0.05
    c, s = np.cos(theta), np.sin(theta)
    # source = T⁻¹ · target, so that T_target_source = (x, y, theta)
    source = (target - [x, y]) @ np.array([[c, -s], [s, c]])
    result = a1slam.register(source, target, max_correspondence_distance=0.3)
    assert result.ok() and result.status == "ok"
    assert np.allclose(result.pose, (x, y, theta), atol=2e-3)
    assert result.matrix.shape == (3, 3) and result.information.shape == (3, 3)
    with pytest.raises(a1slam.InputError, match="gicp.nonsense"):
        a1slam.register(source, target, nonsense=1)


def test_threads_from_python_are_safe(simulated):
    expected = run_in_python(simulated / "scans.log").trajectory()
    results = [None, None]

    def work(i):
        results[i] = run_in_python(simulated / "scans.log").trajectory()

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert np.array_equal(r, expected)

    # One pipeline fed from two threads at once: the calls are serialised, none is lost.
    sim = a1slam.simulate("a1_2", duration=2)
    shared = a1slam.Pipeline()
    done = []

    def feed(scans):
        done.extend(shared.add_scan(s).accepted or True for s in scans)

    halves = [sim.scans[0::2], sim.scans[1::2]]
    threads = [threading.Thread(target=feed, args=(h,)) for h in halves]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(done) == len(sim.scans)
    assert shared.stats()["scans"]["read"] == len(sim.scans)


def test_config_round_trips_through_yaml():
    config = a1slam.Config()
    config.window.size = 7
    config.gicp.kernel = "huber"
    config.motion.use_imu = True
    back = a1slam.Config.from_yaml(config.to_yaml())
    assert back.window.size == 7 and back.gicp.kernel == "huber" and back.motion.use_imu is True
    assert "window.size" in a1slam.Config.keys()


def test_tum_files_round_trip(tmp_path):
    trajectory = np.array([[1.0, 0.0, 0.0, 0.0], [1.1, 0.5, -0.25, 0.3]])
    a1slam.write_tum(str(tmp_path / "t.tum"), trajectory)
    assert np.allclose(a1slam.read_tum(str(tmp_path / "t.tum")), trajectory, atol=1e-9)
