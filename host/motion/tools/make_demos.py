#!/usr/bin/env python3
"""Writes the default stroke demonstrations (host/motion/data/demos/*.csv).

There is no motion capture here, so the "expert" is scripted: the motion a careful human
makes with a 30 mm scoop in the 65 mm source container, phase by phase, each phase a
minimum-jerk movement that starts and ends at rest (people pause between phases), with a
small physiological tremor (0.01 mm, 8-10 Hz) on the position. Poses are the scoop frame
(docs/conventions.md) in the source container frame; columns t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz.

  scoop  (paper Fig. 6): hover above the stroke start, descend while pitching the lip down
         to 25 deg until the blade rides 0.15 mm over the floor, scrape lip-first 27 mm to
         near the wall, lift and level.
  scrape (pile building): toward the robot, heel first at 50 deg pitch so the underside of the floor pushes
         material along the stroke like a blade (0.15 mm over the floor), lift, level.

Run: python3 host/motion/tools/make_demos.py host/motion/data/demos
"""
import math
import os
import sys

LIP_X_MM = 15.0  # half the scoop floor length: lip relative to the scoop origin
RATE_HZ = 100.0


def min_jerk(u):
    u = min(1.0, max(0.0, u))
    return u * u * u * (10 + u * (-15 + 6 * u))


def pose(lip, yaw_deg, pitch_deg):
    """Scoop origin and quaternion for a lip point, yaw (about z) and pitch (about scoop y)."""
    y, p = math.radians(yaw_deg), math.radians(pitch_deg)
    cy, sy, cp, sp = math.cos(y), math.sin(y), math.cos(p), math.sin(p)
    # R = Rz(y) Ry(p); R * (LIP_X, 0, 0) = LIP_X * (cy cp, sy cp, -sp)
    ox = lip[0] - LIP_X_MM * cy * cp
    oy = lip[1] - LIP_X_MM * sy * cp
    oz = lip[2] + LIP_X_MM * sp
    # quaternion of Rz(y) * Ry(p)
    qz = (math.cos(y / 2), 0.0, 0.0, math.sin(y / 2))
    qy = (math.cos(p / 2), 0.0, math.sin(p / 2), 0.0)
    w1, x1, y1, z1 = qz
    w2, x2, y2, z2 = qy
    q = (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
         w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
         w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
         w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)
    return (ox, oy, oz), q


def render(phases, yaw_deg, path):
    """phases: list of (duration_s, lip_end (x, y, z), pitch_end_deg) from a start state."""
    lip, pitch = phases[0]
    rows = []
    t0 = 0.0
    for duration, lip_end, pitch_end in phases[1:]:
        n = int(round(duration * RATE_HZ))
        first = 0 if not rows else 1
        for kk in range(first, n + 1):
            u = min_jerk(kk / n)
            t = t0 + kk / RATE_HZ
            l = [lip[i] + u * (lip_end[i] - lip[i]) for i in range(3)]
            tremor = 0.01 * math.sin(2 * math.pi * 9.0 * t)
            l[0] += tremor
            l[1] += 0.01 * math.sin(2 * math.pi * 8.3 * t + 1.0)
            if l[2] > 1.0:
                l[2] += tremor
            o, q = pose(l, yaw_deg, pitch + u * (pitch_end - pitch))
            rows.append((t, o, q))
        t0 += n / RATE_HZ
        lip, pitch = list(lip_end), pitch_end
    with open(path, "w") as f:
        f.write("t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz\n")
        for t, o, q in rows:
            f.write("%.4f,%.5f,%.5f,%.5f,%.9f,%.9f,%.9f,%.9f\n" % ((t,) + tuple(o) + tuple(q)))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "."
    os.makedirs(out, exist_ok=True)
    clearance = 0.15
    render([((2.0, 0.0, 40.0), 0.0),
            (2.0, (-2.0, 0.0, clearance), 25.0),   # descend, pitch the lip down
            (3.0, (25.0, 0.0, clearance), 25.0),   # scrape along the bottom
            (2.0, (25.0, 0.0, 40.0), 0.0),         # lift and level
            (0.5, (25.0, 0.0, 40.0), 0.0)],        # settle
           0.0, os.path.join(out, "scoop.csv"))
    # Toward the robot (-x), heel first, lip along +x: strokes with the lip pointing at the
    # robot base at more than ~28 deg pitch would cross the wrist singularity.
    render([((20.0, 0.0, 40.0), 0.0),
            (2.0, (22.0, 0.0, clearance), 50.0),   # descend heel first, lip down
            (3.5, (-8.0, 0.0, clearance), 50.0),   # push material along the floor
            (1.5, (-8.0, 0.0, 40.0), 50.0),        # lift clear of the wall
            (1.0, (-8.0, 0.0, 40.0), 0.0),         # level
            (0.5, (-8.0, 0.0, 40.0), 0.0)],
           0.0, os.path.join(out, "scrape.csv"))


if __name__ == "__main__":
    main()
