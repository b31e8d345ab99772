"""The serial robot's hardware: leg kinematics, servo calibration, the SSC-32 protocol, a virtual board.

  spec        the hardware spec (specs/ea308-hardware.toml): geometry, servos, timing, safety
  kinematics  three-joint leg inverse / forward kinematics, ReachError
  poses       foot targets of the leg-states, pulses of a pose, check_reach
  ssc32       encoders and parsers of the Lynxmotion SSC-32 protocol (pure, no I/O)
  virtual     a virtual SSC-32 with a virtual hexapod body, on a pseudo-terminal or a TCP port
  cli         ``fggrl virtual-robot``
"""

from fggrl.hardware.kinematics import ReachError
from fggrl.hardware.poses import check_reach
from fggrl.hardware.spec import Hardware, load_hardware

__all__ = ["Hardware", "ReachError", "check_reach", "load_hardware"]
