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


def between(a, b):
    """Relative pose a^-1 b of (x, y, theta)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = math.cos(a[2]), math.sin(a[2])
    return [c * dx + s * dy, -s * dx + c * dy, math.remainder(b[2] - a[2], 2 * math.pi)]
