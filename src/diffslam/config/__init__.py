"""The core's parameters: one pydantic section per pipeline concern (data, runtime, SLAM, training schedules),
and the reading and validating of a params file (`base`).

`params.yaml` at the repository root holds one top-level key per section (DVC tracks each stage's
section). Each section's model lives in its own module; unknown or mistyped keys are errors that name
the file and the key. The whole file's model, the core's sections with each experiment's, is
`Params`, which the experiments' catalogue assembles (`diffslam.experiments.catalogue`).
"""

from diffslam.config.base import DEFAULT_PARAMS, Section

__all__ = ["DEFAULT_PARAMS", "Section"]
