"""What the main job (:mod:`reports.main_job`) computes, named once for it and the report modules."""

MANOEUVRES = {
    "turning_35": "35 deg turning circle to starboard",
    "zigzag_10": "10/10 zig-zag, first rudder to starboard",
    "zigzag_20": "20/20 zig-zag, first rudder to starboard",
}
"""The manoeuvres of the UQ studies (key: description)."""

VALIDATION_RUNS = {
    # MARIN run (SIMMAN rudder sign: positive to port) -> the MMG manoeuvre it is
    "tc_-35": "turning_35",
    "tc_35": "turning_-35",
    "zz_-20": "zigzag_20",
    "zz_20": "zigzag_20_port",
}

METHODS = ("lsq", "svm", "ann")
METHOD_NAMES = {"lsq": "least squares", "svm": "SVM", "ann": "ANN"}
