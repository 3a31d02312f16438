"""Seeing a run: the drawable snapshot of the sim's world (``scene``), its rendering into
video frames (``video``, OpenCV) and the plots of a run's signals (``plot``, matplotlib).

``missionlang run --video / --plot`` use it (docs/visualisation.md). Importing this package is
cheap: ``scene`` and ``plot`` load nothing heavy at import time (matplotlib only inside
:meth:`missionlang.viz.plot.PlotRecorder.figure`); ``video`` imports cv2, numpy and the sim
adapter (pymunk) and is only imported when a video is asked for. Nothing here may import the
interpreter, the runner or the CLI; the CLI hands the runner these recorders as its
``on_tick`` callback.
"""
