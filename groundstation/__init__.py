"""dolphin-gcs: the ground station — operate any MAVLink vehicle (missions, commands,
parameters, live monitor, telemetry logs, tracking reports, plots and videos).

``client/`` speaks the MAVLink services, one module each; ``cli/`` is the command line, one
module per command group; ``web/`` is the browser front end over the same client, and
``body`` draws the vehicle from the shape it reports (never from the plant's code).
Experiments on the simulator (dolphin-sitl: runs, sweeps, the paper's study) are the other
room, ``sitl_runner``; it drives the vehicle through this package's client. Nothing here
imports it, except ``dolphin-gcs experiment``, which hands the command over to it.
"""
