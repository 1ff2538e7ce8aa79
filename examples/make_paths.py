"""Write the tutorial's two Cartesian paths (README, "Your own robot"), in the r3's workspace.

    python make_paths.py

- ``path.csv``: the path to learn, a horizontal circle of radius 0.25 m at 375 mm/s with the
  gripper downside (the paper's Table 1 circle), every 4 ms.
- ``newpath.csv``: a path never learned, a rectangle 0.3 x 0.2 m at 300 mm/s elsewhere in the
  workspace, every 10 ms as a planner might write it (pathlearn resamples it to the robot's period).
"""

from pathlib import Path

import pathlearn as pl

HERE = Path(__file__).resolve().parent


def main(folder: Path = HERE) -> None:
    circle = pl.paths.circle((0.8, 0.0, 0.8), 0.25, 0.375, dt=0.004)
    rectangle = pl.paths.rectangle((0.6, 0.3, 0.9), 0.3, 0.2, 0.3, dt=0.010)
    for name, path in (("path.csv", circle), ("newpath.csv", rectangle)):
        print(f"wrote {pl.io.write_path(folder / name, path, overwrite=True)}: {path.name}, {path.n_samples} rows every {path.dt * 1e3:g} ms")


if __name__ == "__main__":
    main()
