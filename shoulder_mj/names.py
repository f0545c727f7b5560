"""Names that outside tools and scripts rely on (DESIGN.md "Names"; SPEC §1, §2).

Kept in one place so that readers, the model and the exporters validate against the same lists;
``io.textfiles.read_name_mapping`` reads the small TOML files that translate another lab's labels
into them. Imports nothing of the package: every stage may use it.
"""


LANDMARKS: tuple[str, ...] = (
    "IJ", "PX", "C7", "T8", "SC", "AC", "AA", "TS", "AI", "GH", "EM", "EL", "HU", "US", "RS",
)  # fmt: skip
"""Bony landmarks (SPEC §1); marker files use these bare codes as marker names."""

THORAX_LANDMARKS: tuple[str, ...] = ("IJ", "PX", "C7", "T8")
"""Landmarks on the thorax: they fix the thorax pose, not q."""

GLENOID_LANDMARKS: tuple[str, ...] = ("GC", "IG", "SG", "PG", "AG", "SN")
"""Glenoid points: centre, inferior, superior, posterior, anterior glenoid, spino-glenoid notch
(SPEC §1)."""

COORDINATES: tuple[str, ...] = (
    "sc_axial_rotation",
    "sc_elevation",
    "sc_protraction",
    "ac_tilt",
    "ac_upward_rotation",
    "ac_protraction",
    "gh_plane_of_elevation",
    "gh_elevation",
    "gh_axial_rotation",
    "elbow_flexion",
    "forearm_pronation",
)
"""The 11 generalized coordinates q1..q11, in this order, angles in [rad] (SPEC §1)."""

MUSCLE_GROUPS: tuple[str, ...] = (
    "subclavius",
    "serratus_anterior_upper",
    "serratus_anterior_middle",
    "serratus_anterior_lower",
    "trapezius_c1_c6",
    "trapezius_c7",
    "trapezius_t1",
    "trapezius_t2_t7",
    "levator_scapulae",
    "rhomboid_minor",
    "rhomboid_major_t1_t2",
    "rhomboid_major_t3_t4",
    "pectoralis_minor",
    "pectoralis_major_clavicular",
    "pectoralis_major_sternal",
    "pectoralis_major_ribs",
    "latissimus_dorsi_thoracic",
    "latissimus_dorsi_lumbar",
    "latissimus_dorsi_iliac",
    "deltoid_clavicular",
    "deltoid_acromial",
    "deltoid_scapular",
    "supraspinatus",
    "infraspinatus",
    "subscapularis",
    "teres_minor",
    "teres_major",
    "coracobrachialis",
    "triceps_long",
    "triceps_medial",
    "triceps_lateral",
    "biceps_short",
    "biceps_long",
    "brachialis",
    "brachioradialis",
    "supinator",
    "pronator_teres",
    "flexor_carpi_radialis",
    "flexor_carpi_ulnaris",
    "extensor_carpi_radialis_longus",
    "extensor_carpi_radialis_brevis",
    "extensor_carpi_ulnaris",
)
"""The 42 muscle groups of the model (SPEC §1)."""

EMG_MUSCLES: tuple[str, ...] = (
    "deltoid_clavicular",
    "deltoid_acromial",
    "deltoid_scapular",
    "trapezius_c7",
    "trapezius_t1",
    "trapezius_t2_t7",
    "pectoralis_major_sternal",
    "infraspinatus",
    "teres_major",
    "triceps_long",
    "triceps_lateral",
    "biceps_short",
    "biceps_long",
    "brachialis",
    "flexor_carpi_ulnaris",
)
"""The 15 muscles with surface EMG in the thesis's EMG-assisted load sharing (SPEC §2)."""

