"""CARMEN logs' FLASER lines and relative poses, for the scripts in tools/ (standard library)."""
import gzip
import math


def flaser_lines(path):
    """(timestamp, ranges, laser pose, odometry pose) of each FLASER line, in log order."""
    with gzip.open(path, "rt") if path.endswith(".gz") else open(path) as f:
        for line in f:
            fields = line.split()
            if not fields or fields[0] != "FLASER":
                continue
            n = int(fields[1])
            rest = fields[2 + n:]
            yield (float(rest[6]), [float(r) for r in fields[2:2 + n]],
                   [float(x) for x in rest[0:3]], [float(x) for x in rest[3:6]])


def read_tum(path):
    """{timestamp rounded to 10 ms: (x, y, theta)} of a TUM trajectory."""
    poses = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            t, x, y, _, qx, qy, qz, qw = map(float, line.split())
            poses[round(t, 2)] = (x, y, 2.0 * math.atan2(qz, qw))
    return poses


def scan_points(ranges, max_range):
    """A FLASER scan's points (x, y) in the laser frame, beams between 0.05 m and max_range."""
    # 180 or 181 beams over 180 degrees are 1 degree apart, 360 or 361 half a degree.
    step = math.pi / (len(ranges) - len(ranges) % 2)
    return [(r * math.cos(-0.5 * math.pi + i * step), r * math.sin(-0.5 * math.pi + i * step))
            for i, r in enumerate(ranges) if 0.05 < r < max_range]


def between(a, b):
    """Relative pose a^-1 b of (x, y, theta)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = math.cos(a[2]), math.sin(a[2])
    return [c * dx + s * dy, -s * dx + c * dy, math.remainder(b[2] - a[2], 2 * math.pi)]
