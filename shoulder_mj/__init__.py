"""shoulder_mj: the EPFL scaled-generic shoulder and elbow model (SPEC.md) on Pinocchio, MuJoCo
and ProxSuite."""

__version__ = "0.1.0"
