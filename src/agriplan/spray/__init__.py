"""agriplan.spray: the spraying robot of Ogawa et al. and the spray-uniformity analysis.

The pipeline, one module per stage:

``canopy``      the trellis canopy underside as a height surface (generated or from CSV)
``sensor``      the ultrasonic range finder (60 ms sampling, beam, range limits, no-leaf spots)
``follower``    the paper's distance follower (S/2 averaging, max-range readings left out)
``course``      unit areas and their raster lines, the vehicle moving on between units
``operator``    robot or person holding the nozzle (drift and jitter of speed, distance, line)
``deposit``     nozzle footprints, deposit on a grid, the 256 × 256 camera image
``image``       reading photographs, choosing the channel
``texture``     GLCM (scikit-image) and ASM, IDM, CON
``uniformity``  coverage, coefficients of variation, the grey-level profile, one report
``experiment``  the paper's experiments from one seed

Names are imported lazily, so ``from agriplan.spray import analyse_uniformity`` does not load the
compiled deposit kernel.

Examples
--------
>>> from agriplan.spray import glcm_features
>>> import numpy as np
>>> round(glcm_features(np.eye(4, dtype=np.uint8)).con, 4)
0.5
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "PERSON_OPERATOR",
    "ROBOT_OPERATOR",
    "Canopy",
    "CanopyParams",
    "CardSettings",
    "FollowResult",
    "FollowerSettings",
    "GlcmFeatures",
    "Manipulator",
    "Nozzle",
    "NozzleKind",
    "Operator",
    "OperatorModel",
    "SprayCourse",
    "TrackingError",
    "UltrasonicSensor",
    "UniformityReport",
    "UnitArea",
    "analyse_image_file",
    "analyse_uniformity",
    "canopy_following",
    "compare_operators",
    "deposit_on_grid",
    "drive_course",
    "follow_canopy",
    "generate_canopy",
    "glcm_features",
    "grey_profile",
    "operator_model",
    "raster_course",
    "read_canopy_csv",
    "read_image",
    "render_card",
    "resample_to_width",
    "run_spray_experiment",
    "spray_card",
    "spray_units",
    "write_reports_csv",
]

_WHERE = {
    "Canopy": "canopy",
    "CanopyParams": "canopy",
    "generate_canopy": "canopy",
    "read_canopy_csv": "canopy",
    "UltrasonicSensor": "sensor",
    "FollowResult": "follower",
    "FollowerSettings": "follower",
    "Manipulator": "follower",
    "TrackingError": "follower",
    "follow_canopy": "follower",
    "SprayCourse": "course",
    "UnitArea": "course",
    "raster_course": "course",
    "Operator": "operator",
    "OperatorModel": "operator",
    "operator_model": "operator",
    "PERSON_OPERATOR": "operator",
    "ROBOT_OPERATOR": "operator",
    "drive_course": "operator",
    "Nozzle": "deposit",
    "NozzleKind": "deposit",
    "deposit_on_grid": "deposit",
    "render_card": "deposit",
    "read_image": "image",
    "GlcmFeatures": "texture",
    "glcm_features": "texture",
    "UniformityReport": "uniformity",
    "analyse_image_file": "uniformity",
    "analyse_uniformity": "uniformity",
    "grey_profile": "uniformity",
    "resample_to_width": "uniformity",
    "write_reports_csv": "uniformity",
    "CardSettings": "experiment",
    "canopy_following": "experiment",
    "compare_operators": "experiment",
    "run_spray_experiment": "experiment",
    "spray_card": "experiment",
    "spray_units": "experiment",
}


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'agriplan.spray' has no attribute {name!r}")
    return getattr(importlib.import_module(f"agriplan.spray.{module}"), name)


def __dir__() -> list[str]:
    return sorted(__all__)
