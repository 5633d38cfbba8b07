"""diffslam: differentiable LiDAR SLAM as a training signal for LiDAR deep-learning models.

A reproduction of Kumar et al., "Differentiable SLAM Helps Deep Learning-based LiDAR Perception Tasks"
(BMVC 2023): a differentiable point-to-plane ICP with a soft Levenberg-Marquardt (`diffslam.slam`),
a SLAM loss that compares trajectories from a model's output scans and from target scans, the models
it is applied to (`diffslam.models`), a synthetic LiDAR benchmark and real-format loaders
(`diffslam.data`), metrics (`diffslam.metrics`) and the shared trainer (`diffslam.train`).
"""

from diffslam.errors import DataError, DiffslamError, ParamsError

__all__ = ["DataError", "DiffslamError", "ParamsError"]
__version__ = "0.1.0"
