"""Demonstrations in and out: PX4 ULog (via pyulog), CSV and NPZ, cleaned, with a report of defects.

Main entry point: :func:`load_demonstration`, which dispatches on the file (ULog by its magic bytes, NPZ,
else CSV) and returns a :class:`Demonstration`. :func:`find_maneuvers` lists candidate maneuvers in a long
recording; :func:`summarize_ulog` tells what a ULog file holds. :func:`save_npz` writes a demonstration
(atomically, in the layout of :func:`npz_arrays`); :func:`synthetic_unicycle_demo` makes an exact one.
Quadrotors: :func:`load_px4_quadrotor` (x, y, z, yaw from a PX4 log, NED -> ENU) and
:func:`minsnap_demonstrations` (RotorPy's minimum-snap planner).
"""

from aeroprim.io._clean import NAN_POLICIES
from aeroprim.io._csv import load_csv
from aeroprim.io._demonstration import Defect, Demonstration
from aeroprim.io._intended import IntendedGoal, intended_goal
from aeroprim.io._load import detect_format, load_demonstration
from aeroprim.io._minsnap import minsnap_demonstration, minsnap_demonstrations, minsnap_trajectory
from aeroprim.io._npz import load_npz
from aeroprim.io._npz_write import npz_arrays, save_npz
from aeroprim.io._px4_quadrotor import NED_TO_ENU, QUADROTOR_FRAME, load_px4_quadrotor, ned_to_enu
from aeroprim.io._quaternion import euler_to_quaternion, quaternion_to_euler
from aeroprim.io._segment import Segment, find_maneuvers
from aeroprim.io._synthetic import synthetic_unicycle_demo
from aeroprim.io._ulog import DEFAULT_FIELDS, load_ulog
from aeroprim.io._ulog_file import is_ulog
from aeroprim.io._ulog_summary import FieldInfo, TopicInfo, ULogSummary, summarize_ulog
from aeroprim.io._window import parse_window

__all__ = [
    "DEFAULT_FIELDS",
    "NAN_POLICIES",
    "NED_TO_ENU",
    "QUADROTOR_FRAME",
    "Defect",
    "Demonstration",
    "FieldInfo",
    "IntendedGoal",
    "Segment",
    "TopicInfo",
    "ULogSummary",
    "detect_format",
    "euler_to_quaternion",
    "find_maneuvers",
    "intended_goal",
    "is_ulog",
    "load_csv",
    "load_demonstration",
    "load_npz",
    "load_px4_quadrotor",
    "load_ulog",
    "minsnap_demonstration",
    "minsnap_demonstrations",
    "minsnap_trajectory",
    "ned_to_enu",
    "npz_arrays",
    "parse_window",
    "quaternion_to_euler",
    "save_npz",
    "summarize_ulog",
    "synthetic_unicycle_demo",
]
