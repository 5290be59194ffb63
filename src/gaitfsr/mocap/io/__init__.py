"""Trial readers: C3D and TRC files into a :class:`~gaitfsr.mocap.io.trial.Trial`."""
