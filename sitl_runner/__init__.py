"""dolphin-sitl: experiments on the simulator — start plant and firmware (as processes in
lockstep or real time, or in one process), fly complete runs, sweep parameters, reproduce
the paper's study.

It flies the vehicle through the ground station's client (``groundstation``), as an
operator at a ground station would, and reads the truth from the plant's logs. ``run`` is
one run and ``batch`` many; ``sweep`` searches a grid of parameters (a tuner would stand
beside it, on the same runs) and ``inprocess`` steps firmware and plant in one loop (what
an environment for learning would wrap).
"""
