import os

import matplotlib

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")
# the per-user scene cache on disk stays out of the suite (tests of it point it to tmp_path)
os.environ.setdefault("DCM_GYM_DISK_CACHE", "0")
