# The parsers under fuzzing (tests/fuzz/parsers.hpp knows each by this name).
set(A1SLAM_FUZZ_PARSERS carmen bag config tum g2o imu relations world session mcap db3 ros2msg metadata scans)
