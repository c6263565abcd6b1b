"""Default settings of identification, in a module that imports nothing (the
command line's parsers read them without loading SciPy)."""

#: Default cutoff of the position filter [Hz]: 20 times the highest harmonic of
#: the default 0.1 Hz, 5-harmonic excitation, far below any servo rate.
DEFAULT_CUTOFF = 10.0
#: Share of the log (its end) held out of the fit to score the predictions.
HOLDOUT = 0.2
#: Acceleration limit [rad/s² or m/s²] of the excitation where the URDF has none
#: (URDFs never do).
DEFAULT_ACCELERATION = 8.0
#: Objectives of the excitation design.
OBJECTIVES = ("cond", "logdet")
#: Defaults of the excitation design (:class:`~.excitation.ExcitationSettings`).
EXCITATION_DURATION = 10.0
EXCITATION_HARMONICS = 5
EXCITATION_BASE_FREQUENCY = 0.1
EXCITATION_STARTS = 2
EXCITATION_ITERATIONS = 15
