"""A command program for the robot itself: a ``geometry_msgs/msg/Twist`` bag to replay
(``ros2 bag play``), and the floor space the drive needs.

The Twist of a commanded speed ``v`` and commanded radius ``r_c`` is ``linear.x = v``,
``angular.z = v / r_c``: the yaw rate a differential-drive base controller turns into the
wheel speeds ``v -+ angular.z B / 2`` with its track width ``B`` (the chapter's commanded
radius is that no-slip radius of the wheel speeds). A skid-steered robot then turns
``alpha`` times slower than ``angular.z`` (eq 3: its actual radius is ``alpha r_c``), and
:func:`drive_space` integrates that actual motion.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import kinematics as K
from ..errors import InputError
from ..params import Terrain, Vehicle
from ..programs import Program

#: the topic a ROS base controller listens to for velocity commands
DEFAULT_CMD_TOPIC = "/cmd_vel"


def twist_commands(prog: Program, rate_hz: float = 20.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The program as Twist commands at ``rate_hz``, ending with a stop.

    Parameters
    ----------
    prog : Program
        The command program.
    rate_hz : float
        Command rate [Hz].

    Returns
    -------
    t, linear_x, angular_z : ndarray
        Time from the start [s], ``linear.x`` [m/s] and ``angular.z`` [rad/s]; the last
        command, at the program's end, is zero (the robot stops).
    """
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"rate_hz {rate_hz}: must be a positive number of Hz", param="rate_hz")
    t = np.arange(0.0, prog.duration, 1.0 / rate_hz)
    v, r = prog.commands(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(np.isinf(r), 0.0, v / r)
    return np.append(t, prog.duration), np.append(v, 0.0), np.append(w, 0.0)


@dataclass(frozen=True)
class DriveSpace:
    """The floor the drive covers, in the start frame (x ahead, y to the left, metres).

    Attributes
    ----------
    x_min_m, x_max_m, y_min_m, y_max_m : float
        Bounding box of the wheel contact patches over the drive [m].
    max_distance_m : float
        Farthest the robot's centre gets from its start [m].
    footprint_m : float
        Half-diagonal of the wheel contact rectangle added to the centre's path [m] (add
        the body's overhang and a margin to it).
    alpha : float
        The expansion factor the actual motion was integrated with.
    """

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float
    max_distance_m: float
    footprint_m: float
    alpha: float

    @property
    def size_m(self) -> tuple[float, float]:
        """Length along x and width along y of the box [m]."""
        return self.x_max_m - self.x_min_m, self.y_max_m - self.y_min_m

    def to_dict(self) -> dict[str, Any]:
        """The box as a JSON-ready dict ([m])."""
        lx, ly = self.size_m
        return {"x_min_m": self.x_min_m, "x_max_m": self.x_max_m, "y_min_m": self.y_min_m, "y_max_m": self.y_max_m,
                "length_m": lx, "width_m": ly, "max_distance_m": self.max_distance_m, "footprint_m": self.footprint_m,
                "alpha": self.alpha, "frame": "start pose: x ahead, y to the left"}


def drive_space(prog: Program, vehicle: Vehicle, terrain: Terrain, dt: float = 0.005) -> DriveSpace:
    """The floor space the drive needs: its actual motion (eq 3, the terrain's alpha) integrated.

    Parameters
    ----------
    prog : Program
    vehicle : Vehicle
    terrain : Terrain
        Its ``alpha`` slows the turns.
    dt : float
        Integration step [s] (midpoint rule on the heading).

    Returns
    -------
    DriveSpace
    """
    t = np.arange(0.0, prog.duration + dt, dt)
    v, r = prog.commands(t)
    wl, wr = K.commanded_wheel_speeds(v, r, vehicle.r, vehicle.B)
    vy, yaw = K.body_velocity(np.asarray(wl, float), np.asarray(wr, float), vehicle.r, vehicle.B, terrain.alpha)
    th = np.concatenate([[0.0], np.cumsum((yaw[1:] + yaw[:-1]) / 2 * dt)])
    thm = (th[1:] + th[:-1]) / 2
    vm = (vy[1:] + vy[:-1]) / 2
    x = np.concatenate([[0.0], np.cumsum(vm * np.cos(thm) * dt)])
    y = np.concatenate([[0.0], np.cumsum(vm * np.sin(thm) * dt)])
    foot = math.hypot(vehicle.L / 2, (vehicle.B + vehicle.b) / 2)
    return DriveSpace(float(x.min() - foot), float(x.max() + foot), float(y.min() - foot), float(y.max() + foot),
                      float(np.max(np.hypot(x, y))), foot, float(terrain.alpha))


def write_twist_bag(path: str | Path, prog: Program, *, topic: str = DEFAULT_CMD_TOPIC, rate_hz: float = 20.0,
                    start_time_ns: int = 0) -> str:
    """Write the program as a ROS 2 bag (folder, MCAP storage) of ``geometry_msgs/msg/Twist``.

    The folder appears whole or not at all: written beside the target, then renamed onto it
    (a folder already there is replaced only once the new one is complete).

    Parameters
    ----------
    path : str or Path
        The bag folder to write.
    prog : Program
    topic : str
        The command topic (``/cmd_vel``; a namespaced robot's, e.g. ``/a200_0000/cmd_vel``).
    rate_hz : float
        Command rate [Hz] (a base controller stops the robot when commands stop arriving).
    start_time_ns : int
        Log time of the first command [ns]; ``ros2 bag play`` replays relative times.

    Returns
    -------
    str
        The folder written.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    if not topic.startswith("/") or any(c.isspace() for c in topic):
        raise InputError(f"topic {topic!r}: a ROS topic name starts with / and has no spaces", param="topic")
    t, vx, wz = twist_commands(prog, rate_hz)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    Twist, Vector3 = ts.types["geometry_msgs/msg/Twist"], ts.types["geometry_msgs/msg/Vector3"]
    target = Path(path)
    try:
        work = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".part", dir=str(target.parent)))
    except OSError as e:
        raise InputError(f"{target}: cannot write here: {e.strerror or e}") from None
    old = None
    try:
        bag = work / target.name
        with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
            c = w.add_connection(topic, "geometry_msgs/msg/Twist", typestore=ts)
            for tk, a, b in zip(t, vx, wz):
                msg = Twist(linear=Vector3(x=float(a), y=0.0, z=0.0), angular=Vector3(x=0.0, y=0.0, z=float(b)))
                w.write(c, int(start_time_ns) + int(round(tk * 1e9)), ts.serialize_cdr(msg, c.msgtype))
        if target.exists():
            if not target.is_dir():
                raise InputError(f"{target}: exists and is not a bag folder; not replaced")
            old = work / ".previous"
            os.replace(target, old)
        os.replace(bag, target)
    except OSError as e:
        if old is not None and not target.exists():
            os.replace(old, target)  # put the earlier bag back
        raise InputError(f"{target}: cannot write: {e.strerror or e}") from None
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return str(target)


__all__ = ["DEFAULT_CMD_TOPIC", "DriveSpace", "drive_space", "twist_commands", "write_twist_bag"]
