"""What the EuRoC check scripts share: the shared recording's folder and its CSV reader."""
import os

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT = os.path.join(HERE, "..", "..", "shared", "reference", "data", "vi",
                       "euroc_V1_02_medium_40s_kimera")


def load(path):
    """Rows of an EuRoC CSV (imu0/data.csv, gt0/data.csv) as floats, comments skipped."""
    with open(path) as f:
        return [list(map(float, l.split(","))) for l in f if l.strip() and not l.startswith("#")]
