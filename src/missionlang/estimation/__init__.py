"""Online system identification of the paper's section IV: thrust gain, roll/pitch bias and the
contact-force (acceleration-bias) estimator.

Plain, typed, time-explicit classes; imports numpy only; must not import the interpreter, runner,
adapters or CLI.
"""
