"""Error classes: one root, one subclass per kind of failure (STYLE.md §4)."""


class ShoulderModelError(Exception):
    """Root of every error raised by shoulder_mj."""


class ModelDataError(ShoulderModelError):
    """The model data file is malformed: names the item and the file."""


class InputFileError(ShoulderModelError):
    """A user input file (markers, EMG, motion, storage) is malformed or missing something."""


class InvalidParameterError(ShoulderModelError, ValueError):
    """A parameter passed to an API is out of its valid range."""


class SolverError(ShoulderModelError):
    """A numerical solver failed; carries what it was given and what it returned."""
