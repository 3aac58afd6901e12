#!/usr/bin/env python3
"""Writes docs/data/fog-horizon-segments.csv: 240 long fog segments for
issue 16's "fog to the horizon" (cameras 0.3-15 km, ground targets 20 km
to the geometric horizon at 0-4 km altitude, the sun from 90 deg to -6 deg
elevation, toward, across and away from it), drawn with a fixed seed so
the set is reproducible. Columns as `sky-bake probe-fog --batch` reads.

    python3 scripts/fog-horizon-segments.py > docs/data/fog-horizon-segments.csv
"""
import math
import random

R = 6_360_000.0
CAMERAS_M = [300.0, 1000.0, 3000.0, 6000.0, 10000.0, 15000.0]
TARGETS_M = [0.0, 500.0, 1000.0, 2000.0, 4000.0]
SUN_ZENITH_DEG = [0.0, 30.0, 60.0, 80.0, 85.0, 88.0, 90.0, 92.0, 94.0, 96.0]
AZIMUTH_DEG = [0.0, 45.0, 90.0, 135.0, 180.0]
PER_CAMERA = 40


def horizon_m(h_camera, h_target):
    """Ground distance at which a target at h_target sinks below the
    camera's geometric horizon (both on a sphere of radius R)."""
    a = math.acos(R / (R + h_camera)) + math.acos(R / (R + h_target))
    return R * a


def main():
    rng = random.Random(16)
    print("camera_altitude_m,distance_m,azimuth_deg,sun_zenith_deg,target_altitude_m")
    for h in CAMERAS_M:
        for i in range(PER_CAMERA):
            ht = TARGETS_M[i % len(TARGETS_M)]
            far = horizon_m(h, ht) * 0.98
            near = 20_000.0
            # Log-uniform between 20 km and just inside the horizon; every
            # tenth segment at the horizon itself.
            if i % 10 == 9:
                d = far
            else:
                d = math.exp(rng.uniform(math.log(near), math.log(far)))
            sun = SUN_ZENITH_DEG[rng.randrange(len(SUN_ZENITH_DEG))]
            az = AZIMUTH_DEG[rng.randrange(len(AZIMUTH_DEG))]
            print(f"{h:.0f},{d:.0f},{az:.0f},{sun:.0f},{ht:.0f}")


if __name__ == "__main__":
    main()
