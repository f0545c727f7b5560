"""The model: the data file read into typed objects (``definition``), the subject's
anthropometry, the Pinocchio skeleton, the MuJoCo muscle string paths, the passive structures
(joint stops), and the model's own URDF/MJCF texts from which Pinocchio and MuJoCo are built.
May import ``errors``, ``names`` and ``io``."""
