"""Live per-step stability feedback from a marker stream (thesis §5.2.5).

- ``engine.py``: :class:`LiveProcessor`, frames in, one result per step out, with the
  offline pipeline's definitions (``mocap/steps.py``, ``mocap/events.py``,
  ``measures/``) evaluated on a sliding window with a fixed detection delay;
- ``lsl.py``: Lab Streaming Layer on loopback: the vendors' MoCap metadata layout, the
  replay of a recording and the inlet loop of ``gaitfsr live``;
- ``page.py``: the local web page (Fig. 9 view, running M_L/M_U, the latest step).
"""
