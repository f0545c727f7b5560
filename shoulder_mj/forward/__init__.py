"""Forward dynamics: the deformable cartilage contact (compiled kernel), labrum and
capsule, muscle-driven tracking and the six-DOF GH simulation. May import every earlier stage
(``io``, ``model``, ``kinematics``, ``dynamics``)."""
