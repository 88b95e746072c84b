"""The GroundSegmentation nodelet's segmenter, offline: its YAML parameters for the binding, and a timer.

Benchmarks and tools that compare against the nodelet build ``core.GroundSegmenter(mode, **segmenter_params())``
so that they run the segmenter with the parameters the nodelet loads. The nodelet takes the sensor origin
from TF (auto_origin off): pass ``auto_origin=False`` and give ``segment(points, sensor_origin=(x, y))`` the
sensor's position in base_link.
"""
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional

import yaml

from lidar_local_corrector import param_sets

CONFIG = param_sets.CONFIG_DIR / "ground_segmentation.yaml"
# Start-up parameters of the ROS wrapper in that file (GroundSegmentationRosParams; the parameter test checks
# this list against the header) and the mode (an enum the binding takes apart): not GroundSegmenterParams fields.
WRAPPER_KEYS = frozenset({"target_frame", "tf_timeout_s", "warn_period_s", "queue_size", "cpu_dma_latency_us",
                          "points_min_rate_hz", "points_max_rate_hz", "stale_timeout_s", "max_cloud_delay_s",
                          "mode"})


def segmenter_params(config: Optional[Path] = None, param_set: str = "robot") -> Dict:
    """The GroundSegmenterParams fields of the nodelet's parameters (default: the package's config under
    `param_set`; `config`: one YAML file instead), as keyword arguments of core.GroundSegmenter. The
    nodelet's sensor origin comes from TF: pass auto_origin=False, and the origin to segment()."""
    if config is None:
        values = param_sets.load("ground_segmentation", param_set)
    else:
        values = yaml.safe_load(Path(config).read_text()) or {}
    return {k: v for k, v in values.items() if k not in WRAPPER_KEYS}


def segment_times(segment: Callable[[], object], calls: int, wait: Callable[[], None]) -> List[float]:
    """Wall time of `calls` calls of segment() [s], wait() after each; one untimed call first."""
    segment()
    wait()
    times = []
    for _ in range(calls):
        start = time.perf_counter()
        segment()
        times.append(time.perf_counter() - start)
        wait()
    return times
