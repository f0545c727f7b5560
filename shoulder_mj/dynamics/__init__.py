"""Forces along a motion: inverse dynamics with the constraint multipliers, the
Hill-type musculotendon model, load sharing (SLS, EALS with the GH stability constraint), the GH
joint reaction and humerothoracic moment arms. May import ``io``, ``model``, ``kinematics``."""
