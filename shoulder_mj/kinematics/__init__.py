"""Motions: the scapulothoracic constraints and feasible motions (``motion``), the
rhythm and presets, motion specs, scaling to a subject (anthropometric or from markers),
multi-segment inverse kinematics from markers (``multisegment_ik``, ``reconstruction``), GH centre
estimation, synthetic markers. May import ``io`` and ``model`` (and ``errors``, ``names``)."""
